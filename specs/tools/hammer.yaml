# Claw hammer with the common handle. Tool frame: origin at the handle centre, +z toward the
# head, striking face toward +x, claw toward -x; the STL is in millimetres.
kind: tool
name: hammer
description: >
  Claw hammer. The claw's back is a circular arc (radius 50 mm about the claw centre, at
  x = -25 mm, z = 54 mm) so the hammer rolls on it without slipping when it pries a nail.
mesh: ../../tools_stl/hammer.stl
mesh_scale: 0.001
material:
  name: PLA
  density_kg_m3: 1240.0
  infill: 1.0
  source: >
    NatureWorks Ingeo 4043D technical data sheet, specific gravity 1.24. Print at 100 % infill:
    the tools carry task loads, and the mass then follows from the mesh volume.
mass:
  # From the mesh (tooluse.tools.build.mass_properties) at the material above; checked by a test.
  source: mesh
  mass_kg: 0.151399
  com_m: [-0.0029309, 0.0, 0.0363965]
  inertia_kg_m2:
    - [4.06609e-04, 0.0, 2.2684e-05]
    - [0.0, 4.49529e-04, 0.0]
    - [2.2684e-05, 0.0, 5.32305e-05]
handle:
  # The common handle: a 30 x 20 x 120 mm box centred on the tool frame, long axis z.
  pose: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
  size_m: [0.030, 0.020, 0.120]
action_frames:
  claw:
    description: >
      Where the nail shank sits in the claw slot, on the middle of the claw band. z points
      along the nail from its point toward its head (out of the wood when the claw is engaged;
      the claw centre lies 45.33 mm along +z), y is the rolling axis, x = y cross z.
    pose: {xyz: [-0.06117235, 0.0, 0.081319507], rpy: [3.141592654, 0.923937699, 3.141592654]}
