# Flathead screwdriver with the common handle; shaft along +z, blade edge along the tool y.
kind: tool
name: screwdriver
description: >
  Flathead screwdriver, 7 mm blade, Ø8 mm shaft, all printed in PLA (the thesis printed only
  the handle and used a steel rod as the shaft; the mass below is for the all-PLA print).
mesh: ../../tools_stl/screwdriver.stl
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
  mass_kg: 0.099070
  com_m: [0.0, 0.0, 0.0097289]
  inertia_kg_m2:
    - [2.06218e-04, 0.0, 0.0]
    - [0.0, 2.09938e-04, 0.0]
    - [0.0, 0.0, 9.8482e-06]
handle:
  # The common handle: a 30 x 20 x 120 mm box centred on the tool frame, long axis z.
  pose: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
  size_m: [0.030, 0.020, 0.120]
action_frames:
  tip:
    description: >
      Centre of the blade edge. z points back along the shaft (out of the screw when engaged),
      x along the blade edge, y = z cross x.
    pose: {xyz: [0.0, 0.0, 0.170], rpy: [3.141592654, 0.0, 1.570796327]}
