"""tooluse: benchmark and planner for robot tool use under force and motion constraints.

Implements the system of Holladay, *Force-and-Motion Constrained Planning for Tool Use*
(MIT, 2019) as a declarative benchmark: YAML specs, a constraint graph, pluggable engines.
"""

__version__ = "0.1.0"

__all__ = ["__version__"]
