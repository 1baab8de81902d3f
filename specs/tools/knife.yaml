# Knife with the common handle: a 2.5 mm blade in the tool x-z plane, edge on the -x side.
kind: tool
name: knife
description: >
  Straight knife, 110 mm blade along +z, 40 mm deep (deeper than the handle, so the edge is
  the lowest point when cutting), bevelled edge on the -x side (0.8 mm flat so it
  prints: a blunt edge that crushes rather than slices).
mesh: ../../tools_stl/knife.stl
mesh_scale: 0.001
material:
  name: PLA
  density_kg_m3: 1240.0
  infill: 1.0
  source: >
    NatureWorks Ingeo 4043D technical data sheet, specific gravity 1.24. Print at 100 % infill:
    the tools carry task loads, and the mass then follows from the mesh volume.
mass:
  source: mesh
  mass_kg: 0.101735
  com_m: [3.25e-05, 0.0, 0.0132183]
  inertia_kg_m2:
    - [2.49102e-04, 0.0, 6.30068e-08]
    - [0.0, 2.54249e-04, 0.0]
    - [6.30068e-08, 0.0, 1.11268e-05]
handle:
  # The common handle: a 30 x 20 x 120 mm box centred on the tool frame, long axis z.
  pose: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
  size_m: [0.030, 0.020, 0.120]
action_frames:
  edge:
    description: >
      Midpoint of the cutting edge. z points from the edge into the blade (out of the cut),
      x along the edge toward the tip, y = z cross x (tool -y).
    pose: {xyz: [-0.020, 0.0, 0.117], rpy: [0.0, -1.570796327, -3.141592654]}
