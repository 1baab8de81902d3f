# Workcell of wrench_turning: table, wrench holder, bolt base with an M8 nut on its bolt.
kind: scene
name: wrench_bench
description: >
  The wrench stands jaw down in its holder; an M8 nut (13 mm across flats) sits on the M8 bolt
  of the bolt base, 16.75 mm above its seated position.
fixtures:
  - name: table
    # Table top 0.5 mm below the robot base plane (z = 0) so the base does not touch it.
    pose: {xyz: [0.35, 0.0, -0.0205]}
    shape: {type: box, size_m: [1.0, 1.4, 0.04]}
  - name: holder
    pose: {xyz: [0.40, -0.35, 0.0]}
    shape: {type: mesh, mesh: ../../tools_stl/holder_wrench.stl, scale: 0.001, collision: convex_hull}
  - name: bolt_base
    pose: {xyz: [0.50, 0.20, 0.0]}
    shape: {type: mesh, mesh: ../../tools_stl/bolt_base.stl, scale: 0.001, collision: convex_hull}
    frames:
      # The nut's centre on the bolt axis, z up.
      nut_center: {xyz: [0.0, 0.0, 0.030]}
  - name: nut
    pose: {xyz: [0.50, 0.20, 0.030]}
    shape: {type: mesh, mesh: ../../tools_stl/nut.stl, scale: 0.001, collision: convex_hull}
tool_rest:
  fixture: holder
  # features()["holder_wrench"]["T_holder_tool_rest"] in metres: on the pocket floor
  pose: {xyz: [0.0, 0.0, 0.133229891], rpy: [3.141592654, 0.0, 0.0]}
  # the working end sits 63.3 mm deep in the pocket; rise 6.7 mm more to clear it
  lift_m: 0.07
