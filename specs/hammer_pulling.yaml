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
  # easy: under the soft-finger grasp model the Panda's pads (70 N, mu 0.5) hold no grasp of
  # the hammer, wrench or knife at hard (confirmed in friction-contact simulation: README,
  # "Grasp models"); `--level hard` plans for the hard load where a grasp holds it.
  default: easy
  levels:
    none:
      wrench: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
      source: No task load; the planner still accounts for the tool's own weight.
    easy:
      wrench: [0.0, 0.0, 0.0, 0.0, 0.280, 0.0]
      source: &hammer_physics >
        Nail withdrawal (USDA Forest Products Laboratory, Wood Handbook, eq. 8-1, SI form):
        p = 54.12 G^2.5 D L [N; D, L in mm]. Brad D = 1.6 mm, embedded L = 20 mm. easy: balsa,
        G = 0.16: p = 54.12 x 0.01024 x 1.6 x 20 = 17.7 N. hard: ponderosa pine, G = 0.40:
        p = 54.12 x 0.1012 x 1.6 x 20 = 175 N. The block pushes back on the rolling claw
        directly below the claw centre, so nail force and reaction form a couple about the
        rolling axis y with arm r sin(theta), r = 45.33 mm; taking the withdrawal force as
        falling linearly with the rise r (1 - cos theta) over L, the couple peaks at
        0.0158 m x p near theta = 30 degrees: 0.28 N·m (easy), 2.77 N·m (hard), held as a
        constant bound along the path (as thesis §5). The couple resists the rolling (angle
        -45 degrees about y), hence +m_y.
    hard:
      wrench: [0.0, 0.0, 0.0, 0.0, 2.77, 0.0]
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
