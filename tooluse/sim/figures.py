"""The force-torque and joint-torque traces of executions (thesis Fig. 6.5), as a PNG.

One column per execution (e.g. the plan at its reference load and at a deeper cut): on top the
task wrench applied at the tool's action frame (force components in N, and the moment's
norm in N·m), below every joint's ``|tau| / tau_lim`` with the limit at 1 and the fault, if
any, marked. Time in s from the start of the execution, shown from 1.5 s before the action
(shaded) to 1.5 s after it.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from tooluse.atomic import save_figure
from tooluse.sim.result import SimResult

__all__ = ["trace_figure"]


def trace_figure(runs: Sequence[tuple[str, SimResult]], path: Path, title: str) -> Path:
    """Draw ``runs`` ((label, result) each) side by side into ``path`` (PNG); returns it."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5.2 * len(runs), 6.0), dpi=110)
    FigureCanvasAgg(fig)
    axes = fig.subplots(2, len(runs), squeeze=False, sharex="col")
    for col, (label, r) in enumerate(runs):
        tr = r.trace
        t = np.asarray(tr["t"], dtype=float)
        w = np.asarray(tr["wrench_world"], dtype=float).reshape(-1, 6)
        ratio = np.asarray(tr["torque_ratio"], dtype=float)
        acting = np.array([p is not None and w_row.any() for p, w_row in zip(tr["path"], w,
                                                                             strict=True)])
        top, bottom = axes[0][col], axes[1][col]
        for ax in (top, bottom):
            if acting.any():
                ax.axvspan(t[acting][0], t[acting][-1], color="#f2e6c9", alpha=0.7, lw=0)
            if r.fault_time is not None:
                ax.axvline(r.fault_time, color="#c0392b", lw=1.2, ls="--")
        for k, (name, colour) in enumerate(zip(("f_x", "f_y", "f_z"),
                                               ("#1f77b4", "#2ca02c", "#d62728"),
                                               strict=True)):
            top.plot(t, w[:, k], lw=1.0, color=colour, label=f"{name} (N)")
        top.plot(t, np.linalg.norm(w[:, 3:], axis=1), lw=1.0, color="#7f7f7f",
                 label="|m| (N·m)")
        top.set_title(f"{label}", fontsize=9)
        top.set_ylabel("task wrench at the tool")
        top.legend(fontsize=7, loc="upper left")
        top.grid(alpha=0.3)
        for j in range(ratio.shape[1]):
            bottom.plot(t, ratio[:, j], lw=0.9, label=f"joint {j + 1}")
        bottom.axhline(1.0, color="black", lw=0.8)
        bottom.set_ylim(0, 1.1)
        bottom.set_ylabel("|τ| / τ_lim")
        bottom.set_xlabel("time (s)")
        bottom.legend(fontsize=6, ncols=4, loc="upper left")
        bottom.grid(alpha=0.3)
        verdict = (f"torque fault: joint {r.fault_joint + 1} at {r.fault_time:.2f} s"
                   if r.fault_time is not None and r.fault_joint is not None
                   else "executed cleanly")
        bottom.set_title(verdict, fontsize=8, color="#c0392b" if r.torque_fault else "#27632a")
        if acting.any():  # around the action, where the load is (the paths before and after
            # it are in the trace file)
            lo, hi = t[acting][0] - 1.5, t[acting][-1] + 1.5
            top.set_xlim(lo, hi)
    fig.suptitle(title, fontsize=10)
    fig.subplots_adjust(left=0.08, right=0.98, top=0.9, bottom=0.08, hspace=0.3, wspace=0.25)
    return save_figure(fig, Path(path))
