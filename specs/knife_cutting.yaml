# knife_cutting (thesis §3.1, Fig. 3.7): cut across a sheet with a down-and-across force.
kind: task
name: knife_cutting
description: Score a 3 mm deep cut across a sheet of Play-Doh (easy) or balsa (hard) with a slicing stroke.
robot: panda
tool: knife
scene: knife_bench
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
  # The edge midpoint at the start of the cut line, the edge along the cut, the blade upright;
  # up to 5 mm before the line's start and 0.15 rad of heading either way.
  relative_to: cutting_block.cut_start
  action_frame: edge
  chain:
    - Bw: [[-0.005, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [-0.15, 0.15]]
tool_path:
  # Slice along the edge across the 50 mm sheet while sinking 3 mm into it.
  type: line
  direction: [50.0, 0.0, -3.0]
  length_m: 0.05009
  steps: 10
wrench:
  expressed_in: start
  # easy: the level a plan is made for unless --level says otherwise (the grasps experiment
  # reports at every level which grasps hold: README, "Loads by statics").
  default: easy
  reaction:
    # The blade in its kerf.
    bilateral: {forces: [y]}
    source: >
      Once the edge is in the material, the walls of the cut on either side of the blade keep
      it from sliding across the cut (y of the edge frame). The material's push up and its
      drag along the stroke are the work: the blade slides, so friction there is not a
      reaction the hand can lean on.
  levels:
    none:
      wrench: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
      source: No task load; the planner still accounts for the tool's own weight.
    easy:
      wrench: [-1.0, 0.0, 2.0, 0.0, 0.0, 0.0]
      source: &cut_physics >
        The 0.8 mm flat of the printed edge crushes the material over the 50 mm it spans:
        F_z = sigma x 40 mm^2, and the drag along the cut is F_x = 0.5 F_z (friction of PLA on
        the material plus the work of cutting). easy, Play-Doh (thesis §6.2): it holds its
        shape under its own weight but flows under a light fingertip press of about 5 N on
        1 cm^2, so sigma ~ 50 kPa: F_z = 2 N, F_x = 1 N. hard, balsa across the grain
        (thesis §6.2): crushing strength parallel to the grain ~7 MPa (Wood Handbook values;
        Borrega and Gibson, Mech. Mater. 84, 2015, find radial strength far below axial); we
        take a tenth, 0.7 MPa: F_z = 28 N, F_x = 14 N. The material pushes the edge up (+f_z)
        and drags against the stroke (-f_x).
    hard:
      wrench: [-14.0, 0.0, 28.0, 0.0, 0.0, 0.0]
      source: *cut_physics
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
      allowed_contacts: [[tool, sheet], [tool, cutting_block]]
    - name: act
      variables: [xi_a]
      allowed_contacts: [[tool, sheet], [tool, cutting_block]]
    - name: place
      variables: [xi_p]
      allowed_contacts: [[tool, sheet], [tool, cutting_block]]
planner:
  n_tool_poses: 10
  ik_solutions_per_layer: 10
  birrt_timeout_s: 10.0
  shortcut_timeout_s: 1.0
