"""The one exception root of tooluse.

Every error a user can cause derives from :class:`ToolUseError`; the CLI maps it to a clear
message and exit code 2 instead of a traceback.
"""

from __future__ import annotations

__all__ = ["ToolUseError", "safe_name", "safe_text"]


class ToolUseError(Exception):
    """Base of every user-facing error. ``str(err)`` is the message shown to the user."""

    exit_code: int = 2


_KEEP_NEWLINE = {0x0A}
_BIDI = set(range(0x202A, 0x202F)) | set(range(0x2066, 0x206A)) | {0x200E, 0x200F, 0x061C}


def _escaped(text: str, keep: set[int]) -> str:
    out = []
    for ch in text:
        o = ord(ch)
        if o in keep or not (o < 0x20 or 0x7F <= o < 0xA0 or o in _BIDI):
            out.append(ch)
        else:
            out.append(f"\\x{o:02x}" if o < 0x100 else f"\\u{o:04x}")
    return "".join(out)


def safe_name(name: object) -> str:
    """``str(name)`` fit to print in a one-line message: every control character (C0, DEL,
    C1: terminal escapes, newlines, tabs) and every bidirectional override written as its
    escape (``\\x1b``, ``\\u202e``)."""
    return _escaped(str(name), set())


def safe_text(text: str) -> str:
    """A message fit for a terminal: as :func:`safe_name` but its newlines kept (they
    separate the problems of a message)."""
    return _escaped(text, _KEEP_NEWLINE)
