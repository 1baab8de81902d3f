"""Random streams seeded by content: the same values give the same stream, in any order.

A check or a planner that draws its randomness from a stream seeded by the values it works on
(a grasp, a tool pose, two configurations) gives the same result whichever engine calls it,
in whatever order, however often, and when the re-check calls it again on the plan. Seeds come
from a BLAKE2b digest of the values' bytes (float64 arrays as IEEE 754 bytes with their
shape, strings as UTF-8), so they are the same on every machine and in every process.
"""

from __future__ import annotations

import hashlib
from typing import Any

import numpy as np

__all__ = ["content_key", "content_rng", "content_seed"]


def _feed(h: Any, part: object) -> None:
    if isinstance(part, np.ndarray):
        a = np.ascontiguousarray(part, dtype=float)
        h.update(b"a" + repr(a.shape).encode() + a.tobytes())
    elif isinstance(part, str):
        h.update(b"s" + part.encode())
    elif isinstance(part, bytes):
        h.update(b"b" + part)
    elif isinstance(part, bool | int):
        h.update(b"i" + str(int(part)).encode())
    elif isinstance(part, float):
        h.update(b"f" + np.float64(part).tobytes())
    elif part is None:
        h.update(b"n")
    elif isinstance(part, tuple | list):
        h.update(b"(")
        for p in part:
            _feed(h, p)
        h.update(b")")
    else:
        raise TypeError(f"cannot key a {type(part).__name__}")
    h.update(b"\x00")


def content_key(*parts: object) -> bytes:
    """A 16-byte digest of ``parts`` (arrays, strings, bytes, numbers, None, nested tuples)."""
    h = hashlib.blake2b(digest_size=16)
    for p in parts:
        _feed(h, p)
    return h.digest()


def content_seed(*parts: object) -> int:
    """A non-negative 63-bit seed from ``parts`` (see :func:`content_key`)."""
    return int.from_bytes(content_key(*parts)[:8], "little") >> 1


def content_rng(*parts: object) -> np.random.Generator:
    """``numpy.random.default_rng(content_seed(*parts))``."""
    return np.random.default_rng(content_seed(*parts))
