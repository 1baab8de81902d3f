# Workcell of knife_cutting: table, knife holder, cutting block clamping a sheet of material.
kind: scene
name: knife_bench
description: >
  The knife stands blade down in its holder; the cutting block clamps a 100 x 50 x 20 mm sheet
  (Play-Doh slab or balsa) and stands on a 120 mm pedestal, so the sheet's top is 148 mm above
  the table; the cut runs across the sheet's 50 mm width. The pedestal is needed: the grasps
  that hold the knife against the cutting moment have the pads above and below the handle,
  and the Panda hand, about 200 mm across its finger axis, would hit the table at a lower cut.
fixtures:
  - name: table
    # Table top 0.5 mm below the robot base plane (z = 0) so the base does not touch it.
    pose: {xyz: [0.35, 0.0, -0.0205]}
    shape: {type: box, size_m: [1.0, 1.4, 0.04]}
  - name: holder
    pose: {xyz: [0.40, -0.35, 0.0]}
    shape: {type: mesh, mesh: ../../tools_stl/holder_knife.stl, scale: 0.001, collision: convex_hull}
  - name: pedestal
    pose: {xyz: [0.50, 0.20, 0.06]}
    shape: {type: box, size_m: [0.12, 0.07, 0.12]}
  - name: cutting_block
    pose: {xyz: [0.50, 0.20, 0.12]}
    shape: {type: mesh, mesh: ../../tools_stl/cutting_block.stl, scale: 0.001, collision: convex_hull}
    frames:
      # Start of the cut on the sheet's top surface: x along the cut (block +y), z up.
      cut_start: {xyz: [0.0, -0.025, 0.028], rpy: [0.0, 0.0, 1.570796327]}
  - name: sheet
    pose: {xyz: [0.50, 0.20, 0.138]}
    shape: {type: mesh, mesh: ../../tools_stl/sheet.stl, scale: 0.001, collision: convex_hull}
tool_rest:
  fixture: holder
  # features()["holder_knife"]["T_holder_tool_rest"] in metres: on the pocket floor
  pose: {xyz: [0.0, 0.0, 0.178], rpy: [3.141592654, 0.0, 0.0]}
  # the working end sits 107.5 mm deep in the pocket; rise 7.5 mm more to clear it
  lift_m: 0.115
