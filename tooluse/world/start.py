"""Checks of a task's start, before any planning: a start that is already in collision, or a
tool whose rest pose sits in another fixture, makes every plan fail for a reason no
constraint names. Each is a :class:`~tooluse.spec.findings.Finding` located at the spec field
to change."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from tooluse.spec.findings import Finding
from tooluse.spec.load import parse_spec
from tooluse.world.contacts import ROBOT
from tooluse.world.world import REST_PENETRATION_M, World

__all__ = ["deep_problems", "start_problems"]


def start_problems(world: World) -> list[Finding]:
    """What is wrong with ``world``'s start: the tool at its rest pose in a fixture other than
    its holder (deeper than ``REST_PENETRATION_M``), the robot at its start configuration
    touching anything it may not (fixtures, the resting tool, itself beyond its allowed
    pairs), named by bodies and links with the depth; empty when the start is sound."""
    loaded = world.loaded
    out: list[Finding] = []
    if world.rest_contacts:
        where = _locate(loaded.scene_file, ("tool_rest", "pose"))
        pairs = "; ".join(str(c) for c in world.rest_contacts)
        out.append(where(f"the tool at its rest pose on {loaded.scene.tool_rest.fixture!r} "
                         f"penetrates {pairs}: move the rest pose or the fixture"))
    q0 = loaded.robot.start_configuration
    with world.holding(None):
        hits = [c for c in world.contacts(q0, tolerance=REST_PENETRATION_M)
                if c.a.startswith(ROBOT) or c.b.startswith(ROBOT)]
    hits += world.base_contacts()  # static on static: Bullet's contact pass skips these
    if hits:
        where = _locate(loaded.robot_file, ("start_configuration",))
        pairs = "; ".join(str(c) for c in hits)
        out.append(where(f"the robot at its start configuration collides: {pairs} "
                         f"(in the scene {loaded.scene.name!r}): change start_configuration, "
                         "the robot's base_pose or the fixtures"))
    return out


def deep_problems(files: list[Path]) -> list[Finding]:
    """:func:`start_problems` of every task file among ``files`` that loads, each in a World
    of its own (``tooluse validate --deep``: what ``tooluse plan`` checks before it plans).
    Files that do not load are passed over: their problems are the loader's to say."""
    from tooluse.spec.findings import SpecError
    from tooluse.spec.resolve import load_task
    from tooluse.spec.task import TaskSpec

    out: list[Finding] = []
    for f in files:
        parsed, _ = parse_spec(f)
        if parsed is None or not isinstance(parsed.spec, TaskSpec):
            continue
        try:
            loaded = load_task(f)
        except SpecError:
            continue
        with World(loaded) as world:
            out += start_problems(world)
    return out


def _locate(file: Path, loc: tuple[str, ...]) -> Callable[[str], Finding]:
    """A function making the problem of ``message`` at field ``loc`` of spec ``file``."""
    parsed, _ = parse_spec(file)
    if parsed is None:
        return lambda message: Finding(file, 1, 1, ".".join(loc), message)
    return lambda message: parsed.source.problem(loc, message)
