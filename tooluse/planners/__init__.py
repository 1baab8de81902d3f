"""Motion planners: BiRRT with shortcutting and force-aware layered-graph path following.

Planners are pure: they take functions (sample, distance, extend, collision, IK, FK) and a
``numpy.random.Generator``, never a PyBullet client, so they are tested on synthetic worlds as
well as on the robot.
"""
