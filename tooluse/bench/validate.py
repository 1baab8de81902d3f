"""Experiment ``validate``: the torque model and the torque constraint against PyBullet's
dynamics (thesis §6.4 and Fig. 4.2, in simulation).

One trial is one plan of a task from the trial's seed for ``LOAD_SCALE`` x the task's ``hard``
wrench, made by the adaptive engine with the task's skeleton as written (variant
``torque_on``) or with the torque checks taken out of it (``torque_off``: ``torque`` and ``C2``
removed from every variable, the Fig. 4.2 ablation). The plan is executed in dynamics at the
load it was planned for (:func:`tooluse.sim.execute.simulate_plan`):
does a joint saturate (a torque fault)? For ``torque_on`` plans, each waypoint of the action
is also held still in dynamics under its task wrench
(:func:`~tooluse.sim.execute.simulated_holds`) and the motors' torques compared with what
C2 and the action's ``torque`` constraint predict there (:meth:`World.static_torques` with the
arm's weight, as every built-in task's ``include_arm_gravity`` has it): the error per joint as
a fraction of its limit.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np

from tooluse.bench.experiment import (
    Context,
    Draft,
    Outcome,
    Selection,
    Sized,
    TrialFailed,
    register,
)
from tooluse.bench.grasps import scaled_levels
from tooluse.bench.record import TrialSpec
from tooluse.engine.plan_file import PlanFile, planned_action
from tooluse.engine.solve import solve_task
from tooluse.geometry.se3 import invert
from tooluse.sim.execute import simulate_plan, simulated_holds
from tooluse.spec.resolve import LoadedTask
from tooluse.world.world import World

__all__ = ["TORQUE_CHECKS", "ValidateExperiment", "without_constraints"]

TORQUE_CHECKS = ("torque", "C2")
"""The constraints the ``torque_off`` variant takes out of the skeleton."""
LOAD_SCALE = 4.0
"""Plans are made for, and executed at, the task's ``hard`` wrench times this: the binding
sweep (``grasps``) shows C2 starting to bind at 4-8 x hard on the Panda, and not at 1 x,
where plans with and without the torque checks are alike."""


def without_constraints(loaded: LoadedTask, names: tuple[str, ...]) -> LoadedTask:
    """A copy of ``loaded`` whose skeleton lists none of ``names`` on any variable."""
    sk = loaded.task.skeleton
    variables = [v.model_copy(update={"constraints": [c for c in v.constraints
                                                      if c not in names]})
                 for v in sk.variables]
    task = loaded.task.model_copy(update={"skeleton": sk.model_copy(
        update={"variables": variables})})
    return dataclasses.replace(loaded, task=task)


class ValidateExperiment:
    name = "validate"
    description = ("Plans executed in PyBullet's dynamics: torque faults with the torque "
                   "constraint on and off (Fig. 4.2), and C2's predicted torques at the "
                   "action's waypoints against quasi-static holds")
    time_limit_s = 300.0
    size = Sized(full=25, quick=1)
    variants = ("torque_on", "torque_off")

    def drafts(self, sel: Selection) -> list[Draft]:
        n = self.size.count(sel)
        return [Draft(str(t), v, i, {"engine": "adaptive", "variant": v,
                                     "load_scale": LOAD_SCALE})
                for t in sel.tasks for v in self.variants for i in range(n)]

    def _world(self, ctx: Context, spec: TrialSpec) -> tuple[World, str]:
        """The world of the trial's task as planned (the scaled level added; the torque
        checks removed for ``torque_off``) and the level's name."""
        scale = float(spec.params["load_scale"])
        base, names = scaled_levels(ctx.loaded(spec.task_file), "hard", (scale,))
        if spec.variant == "torque_off":
            base = without_constraints(base, TORQUE_CHECKS)
        world = ctx.memo(("validate_world", spec.task_file, spec.variant, scale),
                         lambda: World(base))
        return world, names[0]

    def run(self, spec: TrialSpec, ctx: Context) -> Outcome:
        world, level = self._world(ctx, spec)
        outcome = solve_task(Path(spec.task_file), seed=spec.seed, engine="adaptive",
                             level=level, world=world)
        if outcome.plan.status != "solved":
            raise TrialFailed(f"no plan: {outcome.plan.reason}",
                              outcome.plan.failed_constraint)
        plan = PlanFile.model_validate(outcome.record)
        sim = simulate_plan(plan, loaded=world.loaded)
        result: dict[str, Any] = {
            "variant": spec.variant, "torque_fault": sim.torque_fault,
            "fault_path": sim.fault_path, "fault_joint": sim.fault_joint,
            "max_torque_ratio": sim.max_torque_ratio,
            "planned_peak_torque_ratio": outcome.summary.get("peak_torque_ratio"),
            "max_tracking_error_rad": sim.max_tracking_error_rad,
            "sim_seconds": sim.sim_seconds, "simulate_wall_seconds": sim.wall_seconds}
        if spec.variant == "torque_on":
            result["torque_error"] = self._holds(world.loaded, plan)
        return Outcome(result)

    @staticmethod
    def _holds(loaded: LoadedTask, plan: PlanFile) -> dict[str, Any]:
        """Predicted against held torques at every action waypoint: per joint the largest
        ``|tau_sim - tau_pred| / tau_lim``, and the largest predicted ratio."""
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
        return {"waypoints": len(Q),
                "max_error_over_limit": err.max(axis=0).round(6).tolist(),
                "max_predicted_ratio": float(np.max(np.abs(pred) / limits)),
                "arm_gravity_in_prediction": loaded.task.planner.include_arm_gravity}


register(ValidateExperiment())
