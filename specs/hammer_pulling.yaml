# hammer_pulling (thesis §3.1, Fig. 3.4): pull a nail with the hammer's claw. The claw slides
# under the nail head with its curved back on the block; the hammer then rolls back on the
# claw's circular back, which lifts the claw and the nail.
kind: task
name: hammer_pulling
description: Pull a nail out of a block with the claw of the hammer, rolling the hammer on its claw.
robot: panda
tool: hammer
scene: hammer_bench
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
  # The claw frame at the nail: its origin 4.67 mm (half the claw band) above the block top,
  # z up along the nail; any heading about the nail.
  relative_to: nail_block.nail_entry
  action_frame: claw
  chain:
    - Tw_e: {xyz: [0.0, 0.0, 0.00467016]}
      Bw: [[0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [-3.141592654, 3.141592654]]
tool_path:
  # Roll 45 degrees on the claw back (radius 50 mm about the claw centre, 45.33 mm above the
  # claw frame): the claw point rises 13.3 mm and moves 7.2 mm back.
  type: roll
  axis: [0.0, 1.0, 0.0]
  center: [0.0, 0.0, 0.04532984]
  contact: [0.0, 0.0, -0.00467016]
  angle_rad: -0.785398163
  steps: 10
wrench:
  expressed_in: start
  # easy: the level a plan is made for unless --level says otherwise (the grasps experiment
  # reports at every level which grasps hold: README, "Loads by statics").
  default: easy
  reaction:
    # The claw's curved back rolls on the block: the fulcrum.
    contacts:
      - name: fulcrum
        fixture: nail_block
        point: rolling
        normal: [0.0, 0.0, 1.0]
        friction_coefficient: 0.3
    source: >
      The block pushes up on the claw's back where it touches (the point of the rolling
      profile on the block top at each waypoint) and holds it by friction: PLA on pine, taken
      as 0.3 (dry polymer-on-wood coefficients are about 0.2-0.5; the low end, assumed, not
      measured). The nail's pull and this reaction leave the hand a force on the handle of
      about (pull x its lever about the fulcrum) / (the hand's lever).
  levels:
    none:
      wrench: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
      source: No task load; the planner still accounts for the tool's own weight.
    easy:
      wrench: [0.0, 0.0, -17.7, 0.0, 0.0, 0.0]
      profile: &withdrawal [1.0, 0.993, 0.972, 0.937, 0.889, 0.827, 0.753, 0.666, 0.567, 0.457, 0.336]
      source: &hammer_physics >
        Nail withdrawal (USDA Forest Products Laboratory, Wood Handbook, eq. 8-1, SI form):
        p = 54.12 G^2.5 D L [N; D, L in mm]. Brad D = 1.6 mm, embedded L = 20 mm. easy: balsa,
        G = 0.16: p = 54.12 x 0.01024 x 1.6 x 20 = 17.7 N. hard: ponderosa pine, G = 0.40:
        p = 54.12 x 0.1012 x 1.6 x 20 = 175 N. The nail pulls the claw back along the nail
        (-z of the start frame). It falls with the embedded length: the profile is
        1 - rise / L at each waypoint, the rise of the claw point along the nail over the
        path (0 to 13.28 mm, from the roll path: tooluse.spec.task.RollPath.poses).
    hard:
      wrench: [0.0, 0.0, -175.0, 0.0, 0.0, 0.0]
      profile: *withdrawal
      source: *hammer_physics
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
      allowed_contacts: [[tool, nail], [tool, nail_head], [tool, nail_block]]
    - name: act
      variables: [xi_a]
      allowed_contacts: [[tool, nail], [tool, nail_head], [tool, nail_block]]
    - name: place
      variables: [xi_p]
      allowed_contacts: [[tool, nail], [tool, nail_head], [tool, nail_block]]
planner:
  n_tool_poses: 10
  ik_solutions_per_layer: 10
  birrt_timeout_s: 10.0
  shortcut_timeout_s: 1.0
