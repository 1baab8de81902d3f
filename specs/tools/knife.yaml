# Knife with the common handle: a 2.5 mm blade in the tool x-z plane, edge on the -x side.
kind: tool
name: knife
description: >
  Straight knife, 110 mm blade along +z, bevelled edge on the -x side (0.8 mm flat so it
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
  mass_kg: 0.096835
  com_m: [3.65e-05, 0.0, 0.0082346]
  inertia_kg_m2:
    - [1.95085e-04, 0.0, -2.369e-07]
    - [0.0, 1.99107e-04, 0.0]
    - [-2.369e-07, 0.0, 9.99616e-06]
handle:
  # The common handle: a 30 x 20 x 120 mm box centred on the tool frame, long axis z.
  pose: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
  size_m: [0.030, 0.020, 0.120]
action_frames:
  edge:
    description: >
      Midpoint of the cutting edge. z points from the edge into the blade (out of the cut),
      x along the edge toward the tip, y = z cross x (tool -y).
    pose: {xyz: [-0.012, 0.0, 0.117], rpy: [0.0, -1.570796327, -3.141592654]}
