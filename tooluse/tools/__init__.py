"""Parametric, 3D-printable tools, tool holders and part rigs (units: millimetres).

- :mod:`tooluse.tools.models`: dimensions and solid construction (manifold3d booleans),
- :mod:`tooluse.tools.build`: build/export every STL, key features, mass properties (SI),
- :mod:`tooluse.tools.checks`: printability checks and brute-force mesh queries.

Submodules are not imported here so that importing :mod:`tooluse.tools` stays cheap.
"""

__all__ = ["build", "checks", "models"]
