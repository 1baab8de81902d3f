"""The world layer: the PyBullet client, kinematics, collisions and IK solvers."""

from tooluse.world.kinematics import KinematicModel, Payload
from tooluse.world.world import Contact, World

__all__ = ["Contact", "KinematicModel", "Payload", "World"]
