# Open-end wrench (13 mm jaw, for an M8 nut) with the common handle; flat in the tool x-z plane.
kind: tool
name: wrench
description: >
  Open-end wrench for a 13 mm across-flats (M8) hex nut; the jaw opens toward +z and the nut
  axis is the tool y axis.
mesh: ../../tools_stl/wrench.stl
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
  mass_kg: 0.101481
  com_m: [0.0, 0.0, 0.0113289]
  inertia_kg_m2:
    - [2.09351e-04, 0.0, 0.0]
    - [0.0, 2.13889e-04, 0.0]
    - [0.0, 0.0, 1.06207e-05]
handle:
  # The common handle: a 30 x 20 x 120 mm box centred on the tool frame, long axis z.
  pose: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
  size_m: [0.030, 0.020, 0.120]
action_frames:
  jaw:
    description: >
      Centre of the jaw (the nut's centre when engaged). z is the nut axis (tool +y), x the
      jaw's opening direction (tool +z), y = z cross x (tool +x). The nut's frame is this frame
      turned by +90 degrees about z.
    pose: {xyz: [0.0, 0.0, 0.110], rpy: [0.0, -1.570796327, -1.570796327]}
