"""Constraints on the decision variables (thesis §4): grasp stability, kinematic and force
feasibility, reachability. Each is a plain function returning a verdict value."""
