"""The width of a box handle between a parallel gripper's pads."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["grip_width"]


def grip_width(T_tool_handle: np.ndarray, handle_size_m: Sequence[float],
               T_ee_tool: np.ndarray) -> float:
    """The handle's width between the pads (m) for grasp ``T_ee_tool`` (the tool frame in the
    end-effector frame): the extent of the handle box (``handle_size_m`` along its axes, at
    ``T_tool_handle`` in the tool frame) along the end effector's y, the closing direction."""
    T_handle_ee = np.linalg.inv(np.asarray(T_tool_handle, dtype=float)) @ np.linalg.inv(
        np.asarray(T_ee_tool, dtype=float))
    return float(np.abs(T_handle_ee[:3, 1]) @ np.asarray(handle_size_m, dtype=float))
