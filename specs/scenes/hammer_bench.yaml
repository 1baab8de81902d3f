# Workcell of hammer_pulling: table, hammer holder, nail block with a protruding nail.
kind: scene
name: hammer_bench
description: >
  The hammer stands head down in its holder; a brad (1.6 mm wire nail) stands in the nail
  block with its head 9.34 mm above the block, the height of the claw band at the slot, so the
  claw slides under the head with its back resting on the block.
fixtures:
  - name: table
    # Table top 0.5 mm below the robot base plane (z = 0) so the base does not touch it.
    pose: {xyz: [0.35, 0.0, -0.0205]}
    shape: {type: box, size_m: [1.0, 1.4, 0.04]}
  - name: holder
    pose: {xyz: [0.40, -0.35, 0.0]}
    shape: {type: mesh, mesh: ../../tools_stl/holder_hammer.stl, scale: 0.001, collision: convex_hull}
  - name: nail_block
    pose: {xyz: [0.50, 0.20, 0.0]}
    shape: {type: mesh, mesh: ../../tools_stl/nail_block.stl, scale: 0.001, collision: convex_hull}
    frames:
      # Where the nail enters the block: the top face centre, z up.
      nail_entry: {xyz: [0.0, 0.0, 0.040]}
  - name: nail
    # Shank from the block top (z = 0.040 in the block frame) up to the head.
    pose: {xyz: [0.50, 0.20, 0.04467]}
    shape: {type: cylinder, radius_m: 0.0008, length_m: 0.00934}
  - name: nail_head
    pose: {xyz: [0.50, 0.20, 0.04984]}
    shape: {type: cylinder, radius_m: 0.002, length_m: 0.001}
tool_rest:
  fixture: holder
  # tooluse.tools.build.features()["holder_hammer"]["T_holder_tool_rest"], in metres: the
  # hammer lowered into its pocket until it rests on the floor.
  pose: {xyz: [0.0175, 0.0, 0.11], rpy: [3.141592654, 0.0, 0.0]}
  # the working end sits 42.5 mm deep in the pocket; rise 7.5 mm more to clear it
  lift_m: 0.05
