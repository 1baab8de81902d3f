"""Parametric, 3D-printable tools, tool holders and part rigs (units: millimetres).

- :mod:`tooluse.tools.models`: the public entry points of the three modules below,
- :mod:`tooluse.tools.primitives`: shared solid primitives (manifold3d booleans), the common
  handle (tool frame) and :class:`~tooluse.tools.primitives.ToolModel`,
- :mod:`tooluse.tools.handtools`: dimensions and solids of the four tools (tool frame),
- :mod:`tooluse.tools.fixtures`: dimensions and solids of the tool holders and part rigs
  (holder / rig frame; nut and sheet in their own centred frames),
- :mod:`tooluse.tools.build`: build/export every STL, key features, mass properties (SI),
- :mod:`tooluse.tools.checks`: printability checks and brute-force mesh queries.

Submodules are not imported here so that importing :mod:`tooluse.tools` stays cheap.
"""

__all__ = ["build", "checks", "fixtures", "handtools", "models", "primitives"]
