"""The constraints by name: the built-ins and those of the ``tooluse.constraints`` entry points.

An entry point of the group names a class (or factory) taking no arguments whose instances
have the attributes of :class:`~tooluse.constraints.base.Constraint`; ``plans``, ``planned``
and ``description`` may be left out (:data:`DEFAULTS`). See :mod:`tooluse.spec.vocabulary`
for what the skeleton validator reads of them.
"""

from __future__ import annotations

from tooluse.constraints.base import Constraint
from tooluse.constraints.collision import CollisionFree
from tooluse.constraints.feasibility import C1, C2
from tooluse.constraints.reachability import C3
from tooluse.constraints.stability import C0, Stable
from tooluse.constraints.torque import Torque
from tooluse.errors import ToolUseError
from tooluse.spec.vocabulary import BUILTIN_CONSTRAINTS, entry_point_constraints

__all__ = ["BUILTINS", "DEFAULTS", "constraint_registry"]

BUILTINS: tuple[type, ...] = (C0, C1, C2, C3, CollisionFree, Torque, Stable)
DEFAULTS = {"plans": False, "planned": False, "description": ""}
"""What an entry point's constraint that does not set these attributes is given (the values
:func:`tooluse.spec.vocabulary.constraint_vocabulary` reads for it too)."""


def constraint_registry() -> dict[str, Constraint]:
    """A fresh instance of every constraint, by name (built-ins first)."""
    found: dict[str, Constraint] = {c.name: c() for c in BUILTINS}  # type: ignore[attr-defined]
    assert list(found) == list(BUILTIN_CONSTRAINTS)
    try:
        plugins = entry_point_constraints()
    except Exception as exc:  # a broken plugin is the user's to fix, with a message
        raise ToolUseError(f"cannot load the registered constraints: {type(exc).__name__}: "
                           f"{exc}") from exc
    for name, obj in plugins.items():
        for attr, value in DEFAULTS.items():
            if not hasattr(obj, attr):
                try:
                    setattr(obj, attr, value)
                except AttributeError:  # slots or frozen: it must say so itself
                    raise ToolUseError(f"constraint {name!r} of the tooluse.constraints entry "
                                       f"points: cannot set {attr}; give it one") from None
        if not isinstance(obj, Constraint):
            raise ToolUseError(f"constraint {name!r} of the tooluse.constraints entry points "
                               "lacks name, guards, reads or check")
        found[name] = obj
    return found
