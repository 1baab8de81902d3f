# UFACTORY xArm 6 with the xArm Gripper, as shipped with PyBullet (pybullet_data).
kind: robot
name: xarm6
description: >
  6-DoF UFACTORY xArm 6 with the xArm Gripper, a four-bar parallel gripper: six revolute
  joints (drive_joint and five that follow it, multiplier 1 by the URDF's <mimic>, which
  PyBullet ignores) move two pads that stay parallel. Joint limits and torque limits (50 N·m
  for joints 1-2, 32 N·m for joints 3-5, 20 N·m for joint 6) are the URDF effort fields, which
  match the xArm Developer Manual's joint table. The URDF has no link between the pads: the
  grasp frame is end_effector_offset on the gripper base.
urdf: pybullet_data:xarm/xarm6_with_gripper.urdf
# Raised 1.5 mm: the base's collision hull (VHACD) reaches 0.53 mm below its mounting face and
# PyBullet pads URDF hulls by 1 mm more; the built-in tables' tops are 0.5 mm below z = 0.
base_pose: {xyz: [0.0, 0.0, 0.0015], rpy: [0.0, 0.0, 0.0]}
arm_joints: [joint1, joint2, joint3, joint4, joint5, joint6]
# xarm_gripper_base_link is link6's frame (the URDF's gripper_fix is the identity): z along
# the approach, y the closing direction (the left pad at +y).
end_effector_link: xarm_gripper_base_link
# The pad centre, from the finger meshes by FK (tests/test_xarm.py recomputes it): the pads are
# 29.5 x 37.5 mm faces whose centre sits 155.0 +- 0.6 mm along z for openings of 18-35 mm (the
# tools' 20 and 30 mm grips) and x = 0 between them. It sinks to 142 mm fully open: the pads
# swing on the four-bar; a grasp is made closed on the handle, where this holds.
end_effector_offset: {xyz: [0.0, 0.0, 0.155], rpy: [0.0, 0.0, 0.0]}
# Hand pointing down 0.2 m above the table, in front of the base (the URDF's zero pose has the
# fingertips below the base plane).
start_configuration: [0.0, -0.5, -0.6, 0.0, 1.1, 0.0]
gripper:
  finger_joints: [drive_joint, left_finger_joint, left_inner_knuckle_joint,
                  right_outer_knuckle_joint, right_finger_joint, right_inner_knuckle_joint]
  # Only the pads touch a held tool; the knuckles must stay clear of it.
  pad_links: [left_finger, right_finger]
  opening:
    kind: table
    source: >
      FK of the URDF: every joint at the drive value, the distance along y of the
      gripper base between the inner faces of the left_finger and right_finger meshes (their
      innermost vertices), drive 0.85 (closed) to 0 (open) in steps of 0.05 rad; linear
      between rows is within 0.02 mm of the linkage (tests/test_xarm.py).
    rows:
      - {opening_m: 0.00164, positions: [0.85, 0.85, 0.85, 0.85, 0.85, 0.85]}
      - {opening_m: 0.00710, positions: [0.80, 0.80, 0.80, 0.80, 0.80, 0.80]}
      - {opening_m: 0.01258, positions: [0.75, 0.75, 0.75, 0.75, 0.75, 0.75]}
      - {opening_m: 0.01808, positions: [0.70, 0.70, 0.70, 0.70, 0.70, 0.70]}
      - {opening_m: 0.02358, positions: [0.65, 0.65, 0.65, 0.65, 0.65, 0.65]}
      - {opening_m: 0.02906, positions: [0.60, 0.60, 0.60, 0.60, 0.60, 0.60]}
      - {opening_m: 0.03452, positions: [0.55, 0.55, 0.55, 0.55, 0.55, 0.55]}
      - {opening_m: 0.03993, positions: [0.50, 0.50, 0.50, 0.50, 0.50, 0.50]}
      - {opening_m: 0.04529, positions: [0.45, 0.45, 0.45, 0.45, 0.45, 0.45]}
      - {opening_m: 0.05058, positions: [0.40, 0.40, 0.40, 0.40, 0.40, 0.40]}
      - {opening_m: 0.05579, positions: [0.35, 0.35, 0.35, 0.35, 0.35, 0.35]}
      - {opening_m: 0.06091, positions: [0.30, 0.30, 0.30, 0.30, 0.30, 0.30]}
      - {opening_m: 0.06592, positions: [0.25, 0.25, 0.25, 0.25, 0.25, 0.25]}
      - {opening_m: 0.07081, positions: [0.20, 0.20, 0.20, 0.20, 0.20, 0.20]}
      - {opening_m: 0.07556, positions: [0.15, 0.15, 0.15, 0.15, 0.15, 0.15]}
      - {opening_m: 0.08018, positions: [0.10, 0.10, 0.10, 0.10, 0.10, 0.10]}
      - {opening_m: 0.08463, positions: [0.05, 0.05, 0.05, 0.05, 0.05, 0.05]}
      - {opening_m: 0.08892, positions: [0.00, 0.00, 0.00, 0.00, 0.00, 0.00]}
  # xArm Gripper datasheet (UFACTORY): 30 N gripping force at most; we command it all, as the
  # gripper's force limit, not a continuous and a peak rating as the Franka Hand's.
  max_grip_force_n: 30.0
  grip_force_n: 30.0
  # The URDF's linkage opens the pads 88.9 mm (the datasheet's stroke is 86 mm).
  max_opening_m: 0.0889
  # A circular patch inside the 20 mm face of the tools' handles (the pad face is larger),
  # as for the Panda's printed fingertips.
  pad_radius_m: 0.010
  # Assumed, not measured, as for the Panda: rubber-faced pads, the low end of 0.5-1.0.
  friction_coefficient: 0.5
  friction_model: patches
  source: >
    UFACTORY xArm Gripper datasheet (30 N, 86 mm); pad geometry from the URDF meshes; pad
    radius and friction as stated above.
# Link pairs within the clearance (0.2 mm between robot links) in every configuration: found
# by sampling random configurations and openings with PyBullet's closest points
# (tests/test_xarm.py: over 50 of them every pair below is within it in all 50, every other
# pair in at most 10, 9 the most seen). The parent-child pairs of the arm meet at
# their joints; the gripper's links meet at the four-bar's joints, whose closed loops PyBullet
# cannot close.
allowed_collisions:
  - [link_base, link1]
  - [link1, link2]
  - [link2, link3]
  - [link3, link4]
  - [link4, link5]
  - [link5, link6]
  - [link6, xarm_gripper_base_link]
  - [xarm_gripper_base_link, left_outer_knuckle]
  - [xarm_gripper_base_link, left_inner_knuckle]
  - [xarm_gripper_base_link, right_outer_knuckle]
  - [xarm_gripper_base_link, right_inner_knuckle]
  - [left_outer_knuckle, left_finger]
  - [left_outer_knuckle, left_inner_knuckle]
  - [left_finger, left_inner_knuckle]
  - [right_outer_knuckle, right_finger]
  - [right_outer_knuckle, right_inner_knuckle]
  - [right_finger, right_inner_knuckle]
