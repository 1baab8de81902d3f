# Franka Emika Panda with the Franka Hand, as shipped with PyBullet (pybullet_data).
kind: robot
name: panda
description: >
  7-DoF Franka Emika Panda with the parallel-jaw Franka Hand. Joint limits and torque limits
  (87 N·m for joints 1-4, 12 N·m for joints 5-7) come from the URDF effort fields, which match
  the Franka datasheet. The grasp (contact) frame is panda_grasptarget: midway between the
  fingertips, y along the finger travel, z the approach direction.
urdf: pybullet_data:franka_panda/panda.urdf
base_pose: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
arm_joints: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5,
             panda_joint6, panda_joint7]
end_effector_link: panda_grasptarget
# Franka's "ready" pose: elbow up, hand pointing down in front of the base.
start_configuration: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
gripper:
  finger_joints: [panda_finger_joint1, panda_finger_joint2]
  # Franka Hand datasheet: 70 N continuous and 140 N maximum grasping force, 80 mm stroke.
  max_grip_force_n: 140.0
  # We command the continuous rating; the 140 N peak is not meant to be held through a task.
  grip_force_n: 70.0
  max_opening_m: 0.08
  # Like the thesis (§5: custom printed fingers that set radius and friction), we fit printed
  # fingertips with a circular pad of 10 mm radius: it just fits the 20 mm face of the handle.
  pad_radius_m: 0.010
  # Assumed, not measured: a rubber-faced pad on printed PLA. Dry rubber on hard, smooth
  # surfaces typically gives 0.5-1.0; we take the low end. Measure yours by tilting a pad-faced
  # block on a printed handle until it slides (mu = tan of the angle) and set finger_friction in
  # the tool file.
  friction_coefficient: 0.5
  # The two pads as patch contacts, each pressed with N: friction and torsion in the elliptic
  # soft-finger cone, the centre of pressure inside the 10 mm patch, the split between the pads
  # free (issue 20: the soft_fingers model, which fixes the torsion split and drops the
  # patches' pressure moments, was 40-80 % conservative against the friction-contact
  # simulation for torsion). Set one_pad to follow the thesis.
  friction_model: patches
  source: Franka Emika, "Panda datasheet" (Franka Hand); pad and friction as stated above.
# Link pairs in contact in PyBullet's convex collision hulls of the stock Panda. Adjacent links
# touch in every configuration (found by sampling 300 random configurations: always in
# contact); panda_link5 touches panda_link7 and panda_hand at q = 0 because link5's convex hull
# covers its recessed wrist; the two fingers touch each other when closed.
allowed_collisions:
  - [panda_link0, panda_link1]
  - [panda_link1, panda_link2]
  - [panda_link2, panda_link3]
  - [panda_link3, panda_link4]
  - [panda_link4, panda_link5]
  - [panda_link5, panda_link6]
  - [panda_link6, panda_link7]
  - [panda_link7, panda_hand]
  - [panda_link5, panda_link7]
  - [panda_link5, panda_hand]
  - [panda_hand, panda_leftfinger]
  - [panda_hand, panda_rightfinger]
  - [panda_leftfinger, panda_rightfinger]
