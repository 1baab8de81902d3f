"""Experiment ``validate``: the torque model, the torque constraint and the grasp constraint
against PyBullet's dynamics (thesis §6.4 and Fig. 4.2, in simulation).

Two ablations, each a pair of variants of plans by the adaptive engine from the trial's seed:

- torque (``torque_on``, ``torque_off``): plans for ``LOAD_SCALE`` x the task's ``hard``
  wrench, made with the task's skeleton as written or with the torque checks (``torque``,
  ``C2``) taken out of it; in both the grasp checks (``C0``, ``stable``) are taken out too, so
  that grasp stability, which no grasp of three tasks has at that load, does not decide which
  plans exist. Executed with the tool held by a fixed constraint: does a joint saturate (a
  torque fault)? For ``torque_on`` plans each waypoint of the action is also held still in
  dynamics under its task wrench (:func:`~tooluse.sim.execute.simulated_holds`) and the
  motors' torques compared with what C2 and the action's ``torque`` constraint predict there
  (:meth:`World.static_torques` with the arm's weight, as every built-in task's
  ``include_arm_gravity`` has it): the error per joint as a fraction of its limit.
- grasp (``grasp_on``, ``grasp_off``): plans for the task's ``hard`` wrench with the skeleton
  as written or with the grasp checks taken out, executed with the pads holding the tool by
  friction (``contact="friction"``): does the tool slip in the hand, or a joint saturate?

Every plan is executed at the load it was planned for
(:func:`tooluse.sim.execute.simulate_plan`), in PyBullet with the URDF's inertial parameters
(the trial's verdicts), and then again (``executions``): in MuJoCo, the second simulator, with
the same grasp (fixed or friction), and, with the fixed grasp where the robot has identified
inertial parameters (a ``dynamics`` file beside its robot file:
:func:`identified_dynamics`), in both simulators with those: the cross-simulator agreement and
what the placeholders change. The simulation puts the whole task wrench on the
tool (the part is not a mechanism there), so the plans are made with the thesis's loads
(``reaction: none``: :func:`~tooluse.constraints.forces.without_reaction`).
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field, NonNegativeFloat, model_validator

from tooluse.bench.experiment import (
    Context,
    Draft,
    Experiment,
    Outcome,
    Selection,
    Sized,
    TrialFailed,
)
from tooluse.bench.grasps import scaled_levels
from tooluse.bench.record import Params, Result, TrialSpec
from tooluse.constraints.forces import without_reaction
from tooluse.engine.plan_file import PlanFile, planned_action
from tooluse.engine.solve import solve_task
from tooluse.geometry.se3 import invert
from tooluse.sim.engines import SIMULATORS, simulator
from tooluse.sim.execute import simulate_plan, simulated_holds
from tooluse.sim.result import SimResult
from tooluse.spec.resolve import (
    LoadedTask,
    declared_kind,
    load_dynamics,
    with_dynamics,
    without_constraints,
)
from tooluse.world.world import World

__all__ = ["EXPERIMENT", "GRASP_CHECKS", "TORQUE_CHECKS", "VARIANTS", "Execution",
           "TorqueError", "ValidateExperiment", "ValidateResult", "identified_dynamics"]

TORQUE_CHECKS = ("torque", "C2")
"""The constraints the ``torque_off`` variant takes out of the skeleton."""
GRASP_CHECKS = ("C0", "stable")
"""The constraints ``grasp_off`` and both torque variants take out of the skeleton."""
LOAD_SCALE = 4.0
"""The torque variants' plans are made for, and executed at, the task's ``hard`` wrench times
this: with the thesis's loads C2 binds on the Panda only at several x hard (the ``grasps``
experiment's C2 scales), and at 1 x plans with and without the torque checks are alike."""
VARIANTS: dict[str, tuple[tuple[str, ...], float, str]] = {
    "torque_on": (GRASP_CHECKS, LOAD_SCALE, "fixed"),
    "torque_off": (GRASP_CHECKS + TORQUE_CHECKS, LOAD_SCALE, "fixed"),
    "grasp_on": ((), 1.0, "friction"),
    "grasp_off": (GRASP_CHECKS, 1.0, "friction"),
}
"""Variant -> (constraints taken out of the skeleton, multiple of ``hard`` planned for and
executed at, how the hand holds the tool in execution)."""
GRASP_SIZE = Sized(full=10, quick=1)
"""Trials per task of each grasp variant: a friction-contact execution takes 30-45 s on the
2-core machine (960 Hz steps), four times a fixed-grasp one."""


class Execution(Result):
    """The trial's plan executed once more: in simulator ``engine`` with the robot's inertial
    parameters ``dynamics`` (``urdf``: the URDF's; else the dynamics file's name), the same
    grasp in execution; the same measures as the trial's own execution (ValidateResult)."""

    engine: str
    dynamics: str
    torque_fault: bool
    fault_joint: int | None = Field(ge=0)
    fault_path: str | None = Field(None, description="the path the fault happened on")
    slip: bool
    max_slip_mm: float = Field(ge=0)
    max_slip_deg: float = Field(ge=0)
    completed: bool
    unstable: bool = Field(False, description="the simulator's integration diverged (a tool "
                           "lost from the hand, flying under the task wrench) and the "
                           "execution stopped there")
    max_torque_ratio: list[NonNegativeFloat]
    simulate_wall_seconds: float = Field(ge=0)


class TorqueError(Result):
    """C2's torque model against quasi-static holds in dynamics at the action's waypoints:
    both as fractions of the limits, signed (waypoints × joints), per joint the largest
    ``|τ_held − τ_predicted| / τ_lim``, the largest predicted ratio of the torque check and
    whether the arm's weight is in that check (the task's ``include_arm_gravity``)."""

    waypoints: int = Field(ge=0)
    predicted_over_limit: list[list[float]]
    held_over_limit: list[list[float]]
    max_error_over_limit: list[NonNegativeFloat]
    max_predicted_ratio: float = Field(ge=0)
    arm_gravity_in_prediction: bool

    @model_validator(mode="after")
    def _shapes(self) -> TorqueError:
        """Waypoints × joints, the same for the prediction and the holds."""
        n = len(self.max_error_over_limit)
        for name in ("predicted_over_limit", "held_over_limit"):
            rows = getattr(self, name)
            if len(rows) != self.waypoints or any(len(r) != n for r in rows):
                raise ValueError(f"{name}: expected {self.waypoints} rows of {n} joints")
        return self


class ValidateParams(Params):
    """A validate trial's parameters: the engine, the variant, the load scale, the
    constraints removed and how the hand holds the tool."""

    engine: str = Field(min_length=1)
    variant: str = Field(min_length=1)
    load_scale: float = Field(ge=0)
    removed: list[str]
    contact: Literal["fixed", "friction"]


class ValidateResult(Result):
    """One plan executed in PyBullet's dynamics (:func:`~tooluse.sim.execute.simulate_plan`):
    its variant and how the hand held the tool, whether a joint saturated (the path, the
    joint (0-based) and the peak |τ| / τ_lim per joint), whether the tool slipped in the hand
    (and how far: mm, degrees), whether it ran to the end, the planned peak torque ratio, the
    largest joint tracking error (rad), the simulated and wall times (s); ``torque_error`` for
    ``torque_on`` plans."""

    variant: str
    contact: str = Field(description="fixed | friction")
    torque_fault: bool
    slip: bool
    max_slip_mm: float = Field(ge=0)
    max_slip_deg: float = Field(ge=0)
    completed: bool
    fault_path: str | None = Field(description="the path the fault happened on")
    fault_joint: int | None = Field(ge=0, description="the joint that saturated, 0-based (the "
                                    "tables show it 1-based)")
    max_torque_ratio: list[NonNegativeFloat]
    planned_peak_torque_ratio: list[NonNegativeFloat] | None = Field(
        description="per joint, as planned: the static torques at the action's waypoints")
    checked_peak_torque_ratio: list[NonNegativeFloat] | None = Field(
        None, description="per joint, what the action's torque check bounds: the static "
        "torques plus the dynamic margin at the waypoints and the segments' midpoints (None "
        "without the check)")
    max_tracking_error_rad: float = Field(ge=0)
    sim_seconds: float = Field(ge=0)
    simulate_wall_seconds: float = Field(ge=0)
    torque_error: TorqueError | None = None
    executions: list[Execution] = Field(
        default_factory=list, description="the plan executed again: in MuJoCo, and (fixed "
        "grasp) in both simulators with the robot's identified inertial parameters")

    @model_validator(mode="after")
    def _joints(self) -> ValidateResult:
        """One ratio per joint wherever joints are counted; a fault on one of them."""
        n = len(self.max_torque_ratio)
        for name in ("planned_peak_torque_ratio", "checked_peak_torque_ratio"):
            per_joint = getattr(self, name)
            if per_joint is not None and len(per_joint) != n:
                raise ValueError(f"{name}: expected {n} joints")
        if self.fault_joint is not None and self.fault_joint >= n:
            raise ValueError(f"fault_joint {self.fault_joint}: the arm has {n} joints")
        if self.torque_error is not None and len(self.torque_error.max_error_over_limit) != n:
            raise ValueError(f"torque_error: expected {n} joints")
        if any(len(e.max_torque_ratio) != n for e in self.executions):
            raise ValueError(f"executions: expected {n} joints")
        return self


class ValidateExperiment(Experiment):
    name = "validate"
    description = ("Plans executed in PyBullet's dynamics and again in MuJoCo's (and with "
                   "identified inertias): torque faults with the torque "
                   "constraint on and off, slips in friction contact with the grasp constraint "
                   "on and off (Fig. 4.2), and C2's predicted torques at the action's "
                   "waypoints against quasi-static holds")
    Result = ValidateResult
    Params = ValidateParams
    time_limit_s = 300.0
    size = Sized(full=25, quick=1)

    def drafts(self, sel: Selection) -> list[Draft]:
        out = []
        for v, (removed, scale, contact) in VARIANTS.items():
            n = (GRASP_SIZE if v.startswith("grasp") else self.size).count(sel)
            out += [Draft(str(t), v, i, {"engine": "adaptive", "variant": v,
                                         "load_scale": scale, "removed": list(removed),
                                         "contact": contact})
                    for t in sel.tasks for i in range(n)]
        return out

    def _world(self, ctx: Context, spec: TrialSpec) -> tuple[World, str]:
        """The world of the trial's task as planned (the scaled level added; the variant's
        checks removed) and the level's name."""
        scale = float(spec.params["load_scale"])
        removed = tuple(str(c) for c in spec.params.get("removed", ()))
        base, names = scaled_levels(without_reaction(ctx.loaded(spec.task_file, spec.robot)),
                                    "hard", (scale,))
        listed = {c for v in base.task.skeleton.variables for c in v.constraints}
        base = without_constraints(base, [c for c in removed if c in listed])
        world = ctx.memo(("validate_world", spec.task_file, spec.robot, removed, scale),
                         lambda: World(base))
        return world, names[0]

    def run(self, spec: TrialSpec, ctx: Context) -> Outcome:
        world, level = self._world(ctx, spec)
        outcome = solve_task(world.loaded.task_file, seed=spec.seed, engine="adaptive",
                             level=level, world=world)
        if outcome.plan.status != "solved":
            raise TrialFailed(f"no plan: {outcome.plan.reason}",
                              outcome.plan.failed_constraint)
        plan = PlanFile.model_validate(outcome.record)
        contact = str(spec.params.get("contact", "fixed"))
        sim = simulate_plan(plan, loaded=world.loaded, contact=contact)
        runs: list[tuple[str, str, LoadedTask]] = [("mujoco", URDF, world.loaded)]
        identified = ctx.memo(("validate_identified", id(world)),  # read its file once
                              lambda: identified_dynamics(world.loaded))
        if identified is not None and contact == "fixed":
            runs += [(e, identified.dynamics.name, identified)  # type: ignore[union-attr]
                     for e in SIMULATORS]
        executions = [_execution(engine, dyn, simulator(engine)(plan, loaded=ld,
                                                                contact=contact))
                      for engine, dyn, ld in runs]
        return Outcome(ValidateResult(
            variant=spec.variant, contact=contact, torque_fault=sim.torque_fault,
            slip=sim.slip, max_slip_mm=round(sim.max_slip_mm, 4),
            max_slip_deg=round(sim.max_slip_deg, 4), completed=sim.completed,
            fault_path=sim.fault_path, fault_joint=sim.fault_joint,
            max_torque_ratio=list(sim.max_torque_ratio),
            planned_peak_torque_ratio=outcome.summary.get("peak_torque_ratio"),
            checked_peak_torque_ratio=next(
                (x.detail.get("peak_ratio_per_joint") for _, x in outcome.recheck.verdicts
                 if x.constraint == "torque" and x.ok), None),  # the re-check computes it
            max_tracking_error_rad=sim.max_tracking_error_rad, sim_seconds=sim.sim_seconds,
            simulate_wall_seconds=sim.wall_seconds,
            torque_error=self._holds(world.loaded, plan) if spec.variant == "torque_on"
            else None, executions=executions))

    @staticmethod
    def _holds(loaded: LoadedTask, plan: PlanFile) -> TorqueError:
        """Predicted against held torques at every action waypoint: both as fractions of the
        limits (k, n), per joint the largest ``|tau_sim - tau_pred| / tau_lim``, and the
        largest predicted ratio (of the torque check, with the arm's weight as the task
        says)."""
        pa = planned_action(plan, loaded)
        T_ee_tool, action, Q = pa.T_ee_tool, pa.action, pa.joint_path
        points_tool = (invert(T_ee_tool) @ action.T_ee_action)[:3, 3]
        with World(loaded) as world, world.holding(T_ee_tool):
            limits = np.asarray(world.torque_limits, dtype=float)
            pred = world.static_torques(Q, action.actions[:, :3, 3], action.wrenches,
                                        arm_gravity=loaded.task.planner.include_arm_gravity)
            full = world.static_torques(Q, action.actions[:, :3, 3], action.wrenches,
                                        arm_gravity=True)
        held = simulated_holds(loaded, Q, T_ee_tool, points_tool, action.wrenches)
        err = np.abs(held - full) / limits
        return TorqueError(waypoints=len(Q),
                           predicted_over_limit=np.round(full / limits, 6).tolist(),
                           held_over_limit=np.round(held / limits, 6).tolist(),
                           max_error_over_limit=err.max(axis=0).round(6).tolist(),
                           max_predicted_ratio=float(np.max(np.abs(pred) / limits)),
                           arm_gravity_in_prediction=loaded.task.planner.include_arm_gravity)


URDF = "urdf"
"""``Execution.dynamics`` of the URDF's own inertial parameters."""


def identified_dynamics(loaded: LoadedTask) -> LoadedTask | None:
    """``loaded`` with its robot's identified inertial parameters: the ``dynamics`` file
    (:mod:`tooluse.spec.dynamics`) beside its robot file whose ``robot`` is this robot (the
    first by file name), or None when there is none."""
    for path in sorted(loaded.robot_file.parent.glob("*.yaml")):
        if declared_kind(path) != "dynamics":
            continue
        dyn = load_dynamics(path)
        if dyn.robot == loaded.robot.name:
            return with_dynamics(loaded, path)
    return None


def _execution(engine: str, dynamics: str, sim: SimResult) -> Execution:
    return Execution(engine=engine, dynamics=dynamics, torque_fault=sim.torque_fault,
                     fault_joint=sim.fault_joint, fault_path=sim.fault_path, slip=sim.slip,
                     max_slip_mm=round(sim.max_slip_mm, 4),
                     max_slip_deg=round(sim.max_slip_deg, 4), completed=sim.completed,
                     unstable=sim.unstable, max_torque_ratio=list(sim.max_torque_ratio),
                     simulate_wall_seconds=sim.wall_seconds)


EXPERIMENT = ValidateExperiment()
