"""Executing plans in PyBullet's dynamics (``tooluse simulate``)."""
