"""The one exception root of tooluse.

Every error a user can cause derives from :class:`ToolUseError`; the CLI maps it to a clear
message and exit code 2 instead of a traceback.
"""

from __future__ import annotations

__all__ = ["ToolUseError"]


class ToolUseError(Exception):
    """Base of every user-facing error. ``str(err)`` is the message shown to the user."""

    exit_code: int = 2
