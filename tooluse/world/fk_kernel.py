"""Forward kinematics of every link, compiled (numba): :meth:`KinematicModel.link_poses`'s loop.

The numpy form walks the tree once per joint for the whole batch, which costs about 8 µs of
Python per joint (some 100 µs per call on the Panda) however few configurations the batch
has; the planners' batches are small. This kernel walks it per configuration in compiled
code. Same arithmetic (a rotation about the joint axis by Rodrigues' formula, a prismatic
joint's travel along it), equal to the numpy form to 1e-12 (a test holds it).

Joint layout (J joints in topological order): ``parent``, ``child`` (J,) link indices,
``origin`` (J, 4, 4), ``kind`` (J,) 0 fixed, 1 revolute, 2 prismatic, ``axis`` (J, 3) unit in
the child frame, ``var`` (J,) index into q or -1, ``fixed`` (J,) the value of a joint that is
not a variable.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

__all__ = ["FIXED", "PRISMATIC", "REVOLUTE", "link_poses_kernel"]

FIXED, REVOLUTE, PRISMATIC = 0, 1, 2


@njit(cache=True)
def link_poses_kernel(q: NDArray[np.float64], T_base: NDArray[np.float64],
                      parent: NDArray[np.int64], child: NDArray[np.int64],
                      origin: NDArray[np.float64], kind: NDArray[np.int64],
                      axis: NDArray[np.float64], var: NDArray[np.int64],
                      fixed: NDArray[np.float64],
                      out: NDArray[np.float64]) -> None:  # pragma: no cover - compiled
    """``out`` (N, L, 4, 4): the world pose of every link at each configuration ``q`` (N, n)."""
    A = np.empty((4, 4))
    R = np.empty((3, 3))
    for t in range(q.shape[0]):
        out[t, 0] = T_base
        for j in range(parent.shape[0]):
            P = out[t, parent[j]]
            G = origin[j]
            for r in range(4):
                for c in range(4):
                    A[r, c] = P[r, 0] * G[0, c] + P[r, 1] * G[1, c] + P[r, 2] * G[2, c] \
                        + P[r, 3] * G[3, c]
            D = out[t, child[j]]
            value = q[t, var[j]] if var[j] >= 0 else fixed[j]
            if kind[j] == FIXED:
                D[:, :] = A
            elif kind[j] == PRISMATIC:
                D[:, :] = A
                for r in range(3):
                    D[r, 3] += (A[r, 0] * axis[j, 0] + A[r, 1] * axis[j, 1]
                                + A[r, 2] * axis[j, 2]) * value
            else:
                x, y, z = axis[j, 0], axis[j, 1], axis[j, 2]
                cs, sn = np.cos(value), np.sin(value)
                C = 1.0 - cs
                R[0, 0], R[0, 1], R[0, 2] = cs + x * x * C, x * y * C - z * sn, x * z * C + y * sn
                R[1, 0], R[1, 1], R[1, 2] = y * x * C + z * sn, cs + y * y * C, y * z * C - x * sn
                R[2, 0], R[2, 1], R[2, 2] = z * x * C - y * sn, z * y * C + x * sn, cs + z * z * C
                for r in range(4):
                    for c in range(3):
                        D[r, c] = A[r, 0] * R[0, c] + A[r, 1] * R[1, c] + A[r, 2] * R[2, c]
                    D[r, 3] = A[r, 3]
