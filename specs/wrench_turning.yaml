# wrench_turning (thesis §3.1, Fig. 3.6): turn a nut on its bolt with an open-end wrench.
kind: task
name: wrench_turning
description: Tighten an M8 nut on its bolt by a 60 degree swing of the open-end wrench.
robot: panda
tool: wrench
scene: wrench_bench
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
  # The jaw centre on the nut's centre, coaxial with the bolt, at any heading (the hex nut is
  # wherever earlier strokes left it; contact between jaw and nut is allowed).
  relative_to: bolt_base.nut_center
  action_frame: jaw
  chain:
    - Bw: [[0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [-3.141592654, 3.141592654]]
tool_path:
  # 60 degrees clockwise seen from above (a typical open-end wrench swing), advancing with the
  # M8 coarse thread (1.25 mm per turn): 0.21 mm down.
  type: screw
  axis: [0.0, 0.0, 1.0]
  point: [0.0, 0.0, 0.0]
  angle_rad: -1.047197551
  pitch_m: 0.00125
  steps: 10
wrench:
  expressed_in: start
  # easy: the level a plan is made for unless --level says otherwise (the grasps experiment
  # reports at every level which grasps hold: README, "Loads by statics").
  default: easy
  reaction:
    # The nut on its bolt: the thread and the bolt take any force at the nut and any moment
    # across the bolt; only the turn about the bolt is resisted by the work torque alone.
    bilateral: {forces: [x, y, z], moments: [x, y]}
    source: >
      A nut threaded on a fixed bolt is held in every direction but its turn about (and
      advance along) the bolt's axis; the advance is the thread's, so the axial force is
      reacted too. The hand need only turn it: push the handle's end with T / L and let the
      bolt take the force, as anyone with a wrench does.
  levels:
    none:
      wrench: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
      source: No task load; the planner still accounts for the tool's own weight.
    easy:
      wrench: [0.0, 0.0, 0.0, 0.0, 0.0, 0.32]
      source: &nut_physics >
        Tightening torque T = K F d (Shigley's Mechanical Engineering Design, nut factor
        K = 0.2), M8 (d = 8 mm). easy: running the nut down against a light 200 N preload:
        T = 0.2 x 200 x 0.008 = 0.32 N·m. hard: a 1.5 kN clamp load, the most a printed PLA
        part under the nut tolerates (bearing area pi/4 (13^2 - 8.4^2) = 77 mm^2 gives
        19 MPa, a third of PLA's ~60 MPa compressive yield): T = 2.4 N·m. The work is this
        torque about the bolt axis (the reaction takes every other component at the nut).
        The nut resists the clockwise (-z) turn, hence +m_z.
    hard:
      wrench: [0.0, 0.0, 0.0, 0.0, 0.0, 2.4]
      source: *nut_physics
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
      allowed_contacts: [[tool, nut], [tool, bolt_base]]
    - name: act
      variables: [xi_a]
      allowed_contacts: [[tool, nut], [tool, bolt_base]]
    - name: place
      variables: [xi_p]
      allowed_contacts: [[tool, nut], [tool, bolt_base]]
planner:
  # The jaw comes down onto the nut along the bolt, whose top is 20 mm above the nut's centre:
  # from 45 mm above, so the free motion ends with the jaw 25 mm clear of the bolt.
  tool_approach_m: 0.045
  n_tool_poses: 10
  ik_solutions_per_layer: 10
  birrt_timeout_s: 10.0
  shortcut_timeout_s: 1.0
