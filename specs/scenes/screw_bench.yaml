# Workcell of screw_driving: table, screwdriver holder, screw block with an M3 screw head.
kind: scene
name: screw_bench
description: >
  The screwdriver stands tip down in its holder; an M3 slotted cheese-head screw (head 5.5 mm
  across, 2 mm tall, 1 mm deep slot) stands in the 3 mm hole of the screw block.
fixtures:
  - name: table
    # Table top 0.5 mm below the robot base plane (z = 0) so the base does not touch it.
    pose: {xyz: [0.35, 0.0, -0.0205]}
    shape: {type: box, size_m: [1.0, 1.4, 0.04]}
  - name: holder
    pose: {xyz: [0.40, -0.35, 0.0]}
    shape: {type: mesh, mesh: ../../tools_stl/holder_screwdriver.stl, scale: 0.001, collision: convex_hull}
  - name: screw_block
    pose: {xyz: [0.50, 0.20, 0.0]}
    shape: {type: mesh, mesh: ../../tools_stl/screw_block.stl, scale: 0.001, collision: convex_hull}
    frames:
      # Bottom of the screw's slot, on the screw axis, z up (block top 0.040 + 2 mm head - 1 mm).
      slot: {xyz: [0.0, 0.0, 0.041]}
  - name: screw_head
    pose: {xyz: [0.50, 0.20, 0.041]}
    shape: {type: cylinder, radius_m: 0.00275, length_m: 0.002}
tool_rest:
  fixture: holder
  # features()["holder_screwdriver"]["T_holder_tool_rest"] in metres: on the pocket floor
  pose: {xyz: [0.0, 0.0, 0.176], rpy: [3.141592654, 0.0, 0.0]}
  # the working end sits 102.5 mm deep in the pocket; rise 7.5 mm more to clear it
  lift_m: 0.11
