"""The thesis's own numbers, as data, each with where it comes from.

Holladay, "Force-and-Motion Constrained Planning for Tool Use", S.M. thesis, MIT 2019,
Chapter 6 ("Experiments", pp. 31-35), cited by table, section and page (the pages of the
thesis's table of contents: §6.1 p. 31, §6.2 p. 32, §6.3 and §6.4 p. 33, §6.5 p. 34). Numbers
are copied exactly as printed, including where they look odd (Table 6.3 prints the same row
for None and Easy). The thesis gives no spread for any
of them and does not say whether Table 6.6's times are means or medians.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = [
    "FIG_6_7",
    "TABLE_6_1",
    "TABLE_6_1_CONSTRAINTS",
    "TABLE_6_3",
    "TABLE_6_6",
    "TABLE_6_6_CONSTRAINTS",
    "TASKS",
    "Fig67Note",
    "Table61",
    "Table63",
    "Table66",
]

TASKS = ("screw_driving", "wrench_turning", "knife_cutting", "hammer_pulling")
"""The four tasks, in the order of Tables 6.1 and 6.6."""

TABLE_6_1_CONSTRAINTS = ("C0", "C1", "C2", "C3", "Kin", "Force", "All")
"""Table 6.1's columns: C0 stability, C1 kinematic feasibility, C2 force feasibility,
C3 reachability, Kin = C1 ∩ C3, Force = C0 ∩ C2, All = all four."""

TABLE_6_6_CONSTRAINTS = ("C0", "C1C2", "C3")
"""Table 6.6's column groups: C0, "C1 and C2" (timed together), C3."""


@dataclass(frozen=True)
class Table61:
    """Table 6.1: grasps (out of ``n``) satisfying each constraint, per task."""

    n: int
    counts: dict[str, dict[str, int]]
    source: str


@dataclass(frozen=True)
class Table63:
    """Table 6.3: mean IK solutions per layer (waypoint w0..w5) per force requirement, for
    one task, averaged over ``runs`` runs of up to ``solutions_per_layer`` solutions."""

    task: str
    runs: int
    solutions_per_layer: int
    levels: dict[str, tuple[float, ...]]
    source: str


@dataclass(frozen=True)
class Table66:
    """Table 6.6: time in s to evaluate each grasp constraint, per task, split into success
    and failure; ``None`` where the thesis prints "-" (no trial failed)."""

    seconds: dict[str, dict[str, dict[str, float | None]]]
    timeout_s: float
    source: str


@dataclass(frozen=True)
class Fig67Note:
    """What the text says of Fig. 6.7 (the figure's bars have no printed numbers)."""

    trials: int
    mean_counts: dict[str, dict[str, float]]
    quote: str
    source: str


TABLE_6_1 = Table61(
    n=500,
    counts={
        "screw_driving": dict(C0=500, C1=271, C2=271, C3=384, Kin=254, Force=271, All=254),
        "wrench_turning": dict(C0=288, C1=397, C2=349, C3=389, Kin=332, Force=190, All=186),
        "knife_cutting": dict(C0=299, C1=364, C2=257, C3=388, Kin=279, Force=186, All=186),
        "hammer_pulling": dict(C0=87, C1=186, C2=135, C3=360, Kin=171, Force=87, All=87),
    },
    source="Holladay 2019, Table 6.1 (§6.1, pp. 31-32: 500 grasps sampled, up to 10 tool "
           "start poses each)",
)

TABLE_6_3 = Table63(
    task="knife_cutting",
    runs=100,
    solutions_per_layer=10,
    levels={
        "none": (8.69, 9.06, 8.96, 8.99, 8.85, 9.08),
        "easy": (8.69, 9.06, 8.96, 8.99, 8.85, 9.08),
        "hard": (6.23, 6.78, 6.45, 6.68, 6.57, 6.76),
    },
    source="Holladay 2019, Table 6.3 (§6.2, pp. 32-33: knife_cutting, averaged over 100 "
           "runs; 10 IK solutions per layer)",
)

TABLE_6_6 = Table66(
    seconds={
        "screw_driving": {"C0": {"success": 0.0002, "failure": None},
                          "C1C2": {"success": 2.14, "failure": 2.60},
                          "C3": {"success": 4.30, "failure": 10.00}},
        "wrench_turning": {"C0": {"success": 0.0003, "failure": 0.0010},
                           "C1C2": {"success": 5.28, "failure": 12.48},
                           "C3": {"success": 3.73, "failure": 10.00}},
        "knife_cutting": {"C0": {"success": 0.0003, "failure": 0.0003},
                          "C1C2": {"success": 4.46, "failure": 13.94},
                          "C3": {"success": 4.00, "failure": 10.00}},
        "hammer_pulling": {"C0": {"success": 0.0003, "failure": 0.0100},
                           "C1C2": {"success": 3.58, "failure": 9.57},
                           "C3": {"success": 4.13, "failure": 10.00}},
    },
    timeout_s=10.0,
    source="Holladay 2019, Table 6.6 (§6.5, p. 34; screw_driving's C0 failure is printed "
           "'-': every grasp was stable; the planner timed out after 10 s)",
)

FIG_6_7 = Fig67Note(
    trials=25,
    mean_counts={"screw_driving": {"sampling": 2.44}},
    quote="for the screwdriver task, the algorithm sampled an average of 2.44 G and T "
          "combinations, but usually only had to plan each of the paths once",
    source="Holladay 2019, §6.5 on Fig. 6.7 (pp. 34-35; the caption: averaged over "
           "twenty-five trials)",
)
