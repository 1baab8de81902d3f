# screw_driving (thesis §3.1, Fig. 3.5): turn a slotted screw a quarter turn with a downward
# push: one wrist stroke, as a person drives a screw (a half turn would need the hand to swing
# the tool 180 degrees about an axis across the Panda's flange: out of reach of its wrist).
kind: task
name: screw_driving
description: Drive an M3 slotted screw a quarter turn into the screw block, pushing down to keep the blade in the slot.
robot: panda
tool: screwdriver
scene: screw_bench
# The grasp set (thesis §5, Fig. 3.3): the pads on a pair of opposite long faces of the common
# 30 x 20 x 120 mm handle, the hand approaching from one of the two other faces, either way up.
# Each family is one TSR on the handle frame: slide along the handle axis by up to 50 mm (the
# 10 mm pad stays on the 120 mm face) and turn about the pad normal by up to 45 degrees.
# "yfaces": pads on the +-y faces (20 mm grip); "xfaces": pads on the +-x faces (30 mm grip).
grasp_set:
  - name: yfaces_from_px_a
    chain:
      - Tw_e: {rpy: [0.0, -1.570796327, 0.0]}
        Bw: [[0.0, 0.0], [0.0, 0.0], [-0.05, 0.05], [0.0, 0.0], [-0.785398163, 0.785398163], [0.0, 0.0]]
  - name: yfaces_from_px_b
    chain:
      - Tw_e: {rpy: [0.0, 1.570796327, -3.141592654]}
        Bw: [[0.0, 0.0], [0.0, 0.0], [-0.05, 0.05], [0.0, 0.0], [-0.785398163, 0.785398163], [0.0, 0.0]]
  - name: yfaces_from_nx_a
    chain:
      - Tw_e: {rpy: [0.0, 1.570796327, 0.0]}
        Bw: [[0.0, 0.0], [0.0, 0.0], [-0.05, 0.05], [0.0, 0.0], [-0.785398163, 0.785398163], [0.0, 0.0]]
  - name: yfaces_from_nx_b
    chain:
      - Tw_e: {rpy: [0.0, -1.570796327, -3.141592654]}
        Bw: [[0.0, 0.0], [0.0, 0.0], [-0.05, 0.05], [0.0, 0.0], [-0.785398163, 0.785398163], [0.0, 0.0]]
  - name: xfaces_from_py_a
    chain:
      - Tw_e: {rpy: [0.0, 1.570796327, -1.570796327]}
        Bw: [[0.0, 0.0], [0.0, 0.0], [-0.05, 0.05], [-0.785398163, 0.785398163], [0.0, 0.0], [0.0, 0.0]]
  - name: xfaces_from_py_b
    chain:
      - Tw_e: {rpy: [0.0, -1.570796327, 1.570796327]}
        Bw: [[0.0, 0.0], [0.0, 0.0], [-0.05, 0.05], [-0.785398163, 0.785398163], [0.0, 0.0], [0.0, 0.0]]
  - name: xfaces_from_ny_a
    chain:
      - Tw_e: {rpy: [0.0, -1.570796327, -1.570796327]}
        Bw: [[0.0, 0.0], [0.0, 0.0], [-0.05, 0.05], [-0.785398163, 0.785398163], [0.0, 0.0], [0.0, 0.0]]
  - name: xfaces_from_ny_b
    chain:
      - Tw_e: {rpy: [0.0, 1.570796327, 1.570796327]}
        Bw: [[0.0, 0.0], [0.0, 0.0], [-0.05, 0.05], [-0.785398163, 0.785398163], [0.0, 0.0], [0.0, 0.0]]
tool_start:
  # The blade tip at the bottom of the screw's slot, coaxial with the screw. The slot can be at
  # any angle (the screw has been turned by earlier strokes), so the heading is free.
  relative_to: screw_block.slot
  action_frame: tip
  chain:
    - Bw: [[0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [-3.141592654, 3.141592654]]
tool_path:
  # A quarter turn clockwise seen from above (-pi/2 about the tip's z, which points up out of
  # the screw), advancing along the thread (M3 pitch 0.5 mm per turn): 0.125 mm down.
  type: screw
  axis: [0.0, 0.0, 1.0]
  point: [0.0, 0.0, 0.0]
  angle_rad: -1.570796327
  pitch_m: 0.0005
  steps: 10
wrench:
  expressed_in: start
  # easy: the level a plan is made for unless --level says otherwise (the grasps experiment
  # reports at every level which grasps hold: README, "Loads by statics").
  default: easy
  reaction:
    # The blade in the slot.
    bilateral: {forces: [y]}
    source: >
      The slot's walls keep the blade from sliding across the slot (y of the tip frame); along
      the slot (x) the blade can slide out of the slot's open ends, and the torque and the
      cam-out push are the work.
  levels:
    none:
      wrench: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
      source: No task load; the planner still accounts for the tool's own weight.
    easy:
      wrench: [0.0, 0.0, 6.0, 0.0, 0.0, 0.06]
      source: &screw_physics >
        Tightening torque T = K F d (Shigley's Mechanical Engineering Design, torque-preload
        relation, nut factor K = 0.2), M3 (d = 3 mm). easy: running the screw down with a
        light 100 N preload: T = 0.2 x 100 x 0.003 = 0.06 N·m. hard: seating it at the
        preload the PLA under the head bears, bearing area pi/4 (5.5^2 - 3.2^2) = 15.7 mm^2 at
        half of PLA's ~60 MPa compressive yield, F = 471 N: T = 0.28 N·m. The blade must be
        pushed into the slot against cam-out, F_ax = T tan(alpha) / r_eff with an assumed
        8 degree blade flank and r_eff = 1.4 mm (a quarter of the 5.5 mm slot): 6 N (easy),
        28 N (hard). The screw resists the turn (-z rotation), hence +m_z, and pushes the
        blade back up, +f_z.
    hard:
      wrench: [0.0, 0.0, 28.0, 0.0, 0.0, 0.28]
      source: *screw_physics
# The plan skeleton of thesis Fig. 3.2: G and T are independent choices; xi_a depends on both;
# the collision-free paths xi_g, xi_m, xi_p connect the stages.
skeleton:
  variables:
    - {name: G, kind: grasp, constraints: [C0, C1, C2, C3]}
    - {name: T, kind: tool_pose, constraints: [C1, C2]}
    - {name: xi_a, kind: action, depends_on: [G, T], constraints: [collision_free, torque, stable]}
    - {name: xi_g, kind: transit, depends_on: [G], from: start, to: grasp,
       constraints: [collision_free]}
    - {name: xi_m, kind: transfer, depends_on: [G, T, xi_a], from: grasp, to: action_start,
       constraints: [collision_free]}
    - {name: xi_p, kind: transfer, depends_on: [G, xi_a], from: action_end, to: grasp,
       constraints: [collision_free]}
  stages:
    - {name: grasp, variables: [G, xi_g]}
    # xi_m ends with the tool on the part, xi_a keeps it there, xi_p starts there.
    - name: move
      variables: [T, xi_m]
      allowed_contacts: [[tool, screw_head], [tool, screw_block]]
    - name: act
      variables: [xi_a]
      allowed_contacts: [[tool, screw_head], [tool, screw_block]]
    - name: place
      variables: [xi_p]
      allowed_contacts: [[tool, screw_head], [tool, screw_block]]
planner:
  n_tool_poses: 10
  ik_solutions_per_layer: 10
  birrt_timeout_s: 10.0
  shortcut_timeout_s: 1.0
