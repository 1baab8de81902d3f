"""Pure-numpy geometry: SE(3) poses, rotations, adjoints, tool-path generators.

Nothing here imports pybullet or reads files.
"""

from tooluse.geometry.se3 import (
    adjoint,
    axis_angle_to_matrix,
    invert,
    make_pose,
    matrix_to_quat_xyzw,
    matrix_to_rpy,
    quat_xyzw_to_matrix,
    rpy_to_matrix,
)

__all__ = [
    "adjoint",
    "axis_angle_to_matrix",
    "invert",
    "make_pose",
    "matrix_to_quat_xyzw",
    "matrix_to_rpy",
    "quat_xyzw_to_matrix",
    "rpy_to_matrix",
]
