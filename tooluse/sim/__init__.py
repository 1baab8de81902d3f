"""The sim layer: plans executed in PyBullet's dynamics on a World's client (``tooluse
simulate``), drawn with its renderer and in matplotlib (``tooluse render``)."""
