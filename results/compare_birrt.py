"""BiRRT of two commits on the same problems (issue 21's before/after of ``bench birrt``).

``bench birrt`` builds its problems with the commit under test, and the problems move when
sampling changes between commits; this script fixes them. Run it with the package of each
commit on ``PYTHONPATH`` (``git worktree add /tmp/old <commit>``):

    PYTHONPATH=/tmp/new python results/compare_birrt.py build problems.json
    PYTHONPATH=/tmp/old python results/compare_birrt.py run problems.json old.json
    PYTHONPATH=/tmp/new python results/compare_birrt.py run problems.json new.json

``build`` makes each built-in task's transit, transfer and return problems
(``tooluse.bench.birrt.build_problems``, seed 0); ``run`` times that commit's World,
``configuration_space`` and ``birrt`` on them: 10 runs after one warm-up, seeds 1-10, the
time of the whole query (planning + shortcutting + certification), the paths found and the
PyBullet queries (``Space.checks``) per run, as medians. Only APIs both commits have.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from tooluse.spec import load_task
from tooluse.world import World

TASKS = ["hammer_pulling", "screw_driving", "wrench_turning", "knife_cutting"]
SPECS = Path(__import__("tooluse").__file__).parent.parent / "specs"


def build(out: Path) -> None:
    from tooluse.bench.birrt import build_problems

    problems = []
    for task in TASKS:
        loaded = load_task(SPECS / f"{task}.yaml")
        with World(loaded) as world:
            for p in build_problems(loaded, world, np.random.default_rng(0)):
                problems.append({
                    "task": task, "name": p.name, "start": p.start.tolist(),
                    "goal": p.goal.tolist(), "allowed": [list(a) for a in p.allowed],
                    "grasp": None if p.T_ee_tool is None else np.asarray(p.T_ee_tool).tolist()})
    out.write_text(json.dumps(problems))


def run(problems_file: Path, out: Path, runs: int = 10) -> None:
    from tooluse.planners.birrt import birrt
    from tooluse.world.spaces import configuration_space

    rows, worlds = [], {}
    for pr in json.loads(problems_file.read_text()):
        loaded = load_task(SPECS / f"{pr['task']}.yaml")
        world = worlds.get(pr["task"]) or worlds.setdefault(pr["task"], World(loaded))
        p = loaded.task.planner
        grasp = None if pr["grasp"] is None else np.array(pr["grasp"])
        times, found, checks = [], 0, []
        with world.holding(grasp):
            for seed in range(runs + 1):
                start = np.array(pr["start"])
                world.set_configuration(start)
                space = configuration_space(world, [tuple(a) for a in pr["allowed"]],
                                            min_clearance=p.clearance_m)
                r = birrt(start, space, np.random.default_rng(seed),
                          goals=[np.array(pr["goal"])], step=p.birrt_step_rad,
                          timeout_s=p.birrt_timeout_s, shortcut_s=p.shortcut_timeout_s,
                          goal_sample_probability=p.goal_sample_probability,
                          max_iterations=p.birrt_max_iterations)
                if seed == 0:
                    continue  # the warm-up: compiled code, caches
                times.append(r.plan_seconds + r.shortcut_seconds)
                found += bool(r.ok)
                checks.append(space.checks)
        rows.append({"name": pr["name"], "median_s": float(np.median(times)), "found": found,
                     "runs": runs, "pybullet_queries": float(np.median(checks))})
        print(f"{pr['name']}: {rows[-1]['median_s']:.4f} s, {found}/{runs}", flush=True)
    out.write_text(json.dumps(rows))


if __name__ == "__main__":
    if sys.argv[1] == "build":
        build(Path(sys.argv[2]))
    else:
        run(Path(sys.argv[2]), Path(sys.argv[3]))
