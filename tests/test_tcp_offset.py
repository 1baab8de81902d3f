"""A grasp frame given as an offset from a URDF link (robot spec ``end_effector_offset``, a
TCP): the Panda described through ``panda_hand`` and the 105 mm offset of its own
``panda_grasptarget`` is the same robot: the same FK in numpy and in PyBullet, the same
plan, and the independent referee accepts it."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from tests.referee import referee
from tooluse.engine.solve import solve_task
from tooluse.spec import load_task
from tooluse.spec.urdf import TCP_LINK
from tooluse.world import World


def _offset_panda(spec_copy: Path) -> None:
    robot = spec_copy / "robots" / "panda.yaml"
    text = robot.read_text()
    assert "end_effector_link: panda_grasptarget" in text
    robot.write_text(text.replace(
        "end_effector_link: panda_grasptarget",
        "end_effector_link: panda_hand\nend_effector_offset: {xyz: [0.0, 0.0, 0.105]}"))


def test_an_offset_grasp_frame_is_the_link_it_stands_for(spec_copy: Path,
                                                          tmp_path: Path) -> None:
    task = spec_copy / "screw_driving.yaml"
    original = load_task(task)
    _offset_panda(spec_copy)
    offset = load_task(task)
    assert offset.ee_link == TCP_LINK and original.ee_link == "panda_grasptarget"
    rng = np.random.default_rng(0)
    with World(original) as a, World(offset) as b:
        assert b.ee_link == TCP_LINK
        lo, hi = a.lower, a.upper
        for q in rng.uniform(lo, hi, size=(20, len(lo))):
            np.testing.assert_allclose(b.fk(q), a.fk(q), atol=1e-12)
            b.set_configuration(q)  # PyBullet's link of the added frame, too
            s = b.client.getLinkState(b.robot_id, b.ee_index, computeForwardKinematics=1)
            np.testing.assert_allclose(s[4], a.fk(q)[:3, 3], atol=1e-6)
    out = solve_task(task, seed=0)
    assert out.plan.status == "solved"
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(out.record))
    report = referee(path)
    assert report["ok"], report["problems"]
