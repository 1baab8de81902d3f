"""Constraints on the decision variables (thesis §4): registered objects of one shape
(:mod:`~tooluse.constraints.base`), by name in :mod:`~tooluse.constraints.registry`.

Built-in: C0 (grasp stability, :mod:`~tooluse.constraints.stability`), C1 and C2 (kinematic
and force feasibility, :mod:`~tooluse.constraints.feasibility` over the shared IK table of
:mod:`~tooluse.constraints.table`), C3 (reachability, :mod:`~tooluse.constraints.reachability`
with the motions of :mod:`~tooluse.constraints.motion`), ``collision_free``
(:mod:`~tooluse.constraints.collision`), ``torque`` (:mod:`~tooluse.constraints.torque`) and
``stable``.
"""
