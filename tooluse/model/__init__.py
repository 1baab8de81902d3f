"""The model layer: what the constraint graph assigns, and the graph itself.

Typed values of the decision variables (:mod:`~tooluse.model.values`: grasp, tool pose, joint
paths with their segments), the graph compiled from a task's plan skeleton
(:mod:`~tooluse.model.graph`), an :class:`~tooluse.model.assignment.Assignment` keyed by the
skeleton's own variable names, the end-effector reference of the action
(:mod:`~tooluse.model.action`), the samplers of G and T (:mod:`~tooluse.model.samplers`), a
task compiled against a World (:mod:`~tooluse.model.problem`) and content-seeded random streams
(:mod:`~tooluse.model.seeds`). Nothing here runs a check or plans a path.
"""

from tooluse.model.action import ActionReference, action_reference
from tooluse.model.assignment import Assignment
from tooluse.model.graph import KINDS, Graph, VariableNode, compile_graph
from tooluse.model.problem import Problem
from tooluse.model.values import Grasp, JointPath, Segment, ToolPose

__all__ = [
    "KINDS",
    "ActionReference",
    "Assignment",
    "Graph",
    "Grasp",
    "JointPath",
    "Problem",
    "Segment",
    "ToolPose",
    "VariableNode",
    "action_reference",
    "compile_graph",
]
