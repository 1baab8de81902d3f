"""What the part and its fixture can push back with (issue 20): a task's ``wrench.reaction``.

A level's wrench is the *work*: what the part resists the tool's motion with (the nut's
torque about its bolt, the nail's pull). The reaction says which other wrenches the part can
supply, so that the hand holds only the rest:

* ``bilateral``: forces along and moments about named axes of the start frame (the action
  frame at the start of the tool path, fixed to the part), at its origin, in either sense (a
  nut on its bolt: forces along x, y, z and moments about x, y);
* ``contacts``: unilateral point contacts with Coulomb friction (the hammer's head on the
  block as the claw's fulcrum): a point and the direction the part pushes the tool, in the
  start frame, on a named fixture; ``point: rolling`` is where a ``roll`` tool path's profile
  touches the part at each waypoint.

``reaction: none`` (the default) is the thesis's model: the whole wrench is on the hand.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field, NonNegativeFloat, field_validator, model_validator

from tooluse.spec.base import Identifier, StrictModel, Vec3, require_distinct

__all__ = ["AXES", "Axis", "Bilateral", "ContactSpec", "ReactionSpec", "contact_on_surface",
           "holds_alone", "reaction_columns"]

Axis = Literal["x", "y", "z"]
AXES: tuple[Axis, ...] = ("x", "y", "z")

ON_SURFACE_M = 1e-3
"""How far (m) a contact point may lie from its fixture's surface (at the nominal start
pose, every TSR bound at its middle): a point off the part is a typing error."""


class Bilateral(StrictModel):
    """Forces along and moments about axes of the start frame, at its origin, either sense."""

    forces: list[Axis] = Field(default_factory=list, description="axes of the start frame "
                               "along which the part takes any force")
    moments: list[Axis] = Field(default_factory=list, description="axes of the start frame "
                                "about which the part takes any moment")

    @field_validator("forces", "moments")
    @classmethod
    def _distinct(cls, axes: list[Axis]) -> list[Axis]:
        require_distinct(axes)
        return axes

    @model_validator(mode="after")
    def _leaves_something(self) -> Bilateral:
        if len(self.forces) == 3 and len(self.moments) == 3:
            raise ValueError("a bilateral set of all six axes holds the tool by itself and "
                             "leaves nothing for the hand; list the axes the part cannot "
                             "resist out of moments (a nut turns about its bolt: moments "
                             "[x, y])")
        if not self.forces and not self.moments:
            raise ValueError("expected at least one axis in forces or moments")
        return self

    def columns(self) -> np.ndarray:
        """The unit wrenches ``[f, m]`` (6, k) the set spans, start axes about its origin."""
        cols = [np.eye(6)[:, AXES.index(a)] for a in self.forces]
        cols += [np.eye(6)[:, 3 + AXES.index(a)] for a in self.moments]
        return np.stack(cols, axis=1)


class ContactSpec(StrictModel):
    """A unilateral point contact with friction between the tool and the part."""

    name: Identifier = Field(description="name of the contact, e.g. fulcrum")
    fixture: Identifier = Field(description="the fixture the point lies on")
    point: Vec3 | Literal["rolling"] = Field(
        description="the contact point in the start frame (m), or 'rolling': where a roll "
        "tool path's profile touches the part at each waypoint")
    normal: Vec3 = Field(description="the direction the part pushes the tool, start frame "
                         "(normalised on use)")
    friction_coefficient: NonNegativeFloat = Field(le=2.0, description="Coulomb friction "
                                                   "between tool and part at the point (0: "
                                                   "frictionless; at most 2)")

    @field_validator("normal")
    @classmethod
    def _nonzero(cls, v: tuple[float, float, float]) -> tuple[float, float, float]:
        if float(np.linalg.norm(v)) < 1e-9:
            raise ValueError(f"expected a nonzero normal vector, got {list(v)}")
        return v


class ReactionSpec(StrictModel):
    """The wrenches the part and its fixture can supply (module docstring)."""

    bilateral: Bilateral | None = Field(None, description="a bilateral set at the start "
                                        "frame's origin")
    contacts: list[ContactSpec] = Field(default_factory=list, description="unilateral "
                                        "contacts with friction")
    source: str = Field(min_length=1, description="why the part can supply these")

    @field_validator("contacts")
    @classmethod
    def _unique(cls, contacts: list[ContactSpec]) -> list[ContactSpec]:
        require_distinct([c.name for c in contacts])
        return contacts

    @model_validator(mode="after")
    def _something(self) -> ReactionSpec:
        if self.bilateral is None and not self.contacts:
            raise ValueError("expected a bilateral set or contacts (or reaction: none)")
        return self


def contact_on_surface(point: np.ndarray, vertices: np.ndarray, faces: np.ndarray) -> float:
    """The distance (m) of ``point`` (3,) from the surface of the triangle mesh ``vertices``
    (v, 3), ``faces`` (f, 3): the least over its triangles of the distance to the closest
    point of each (Ericson, Real-Time Collision Detection, 5.1.5, vectorised)."""
    p = np.asarray(point, dtype=float)
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    ab, ac, ap = b - a, c - a, p - a
    d1, d2 = (ab * ap).sum(1), (ac * ap).sum(1)
    bp, cp = p - b, p - c
    d3, d4 = (ab * bp).sum(1), (ac * bp).sum(1)
    d5, d6 = (ab * cp).sum(1), (ac * cp).sum(1)
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = 1.0 / (va + vb + vc)
        v, w = vb * denom, vc * denom
        q = a + ab * v[:, None] + ac * w[:, None]  # inside the face
        t_ab = np.clip(d1 / (d1 - d3), 0, 1)
        t_ac = np.clip(d2 / (d2 - d6), 0, 1)
        t_bc = np.clip((d4 - d3) / ((d4 - d3) + (d5 - d6)), 0, 1)
    edges = np.stack([a + ab * t_ab[:, None], a + ac * t_ac[:, None],
                      b + (c - b) * t_bc[:, None], a, b, c])  # (6, f, 3)
    inside = (va >= 0) & (vb >= 0) & (vc >= 0)
    cand = np.where(inside[None, :, None], q[None], edges)
    d = np.linalg.norm(np.nan_to_num(cand, nan=np.inf) - p, axis=2)
    return float(np.min(d))


def reaction_columns(reaction: ReactionSpec, points: np.ndarray) -> tuple[np.ndarray, list[
        tuple[str, int, float]]]:
    """The unit wrenches the reaction spans, ``[f, m]`` in start axes about the start frame's
    origin, with the contacts at ``points`` (..., c, 3) (start frame, one per contact; any
    leading axes, e.g. one set per waypoint): (..., 6, nr), and their blocks
    ``(kind, size, mu)``: the bilateral set (free), then each contact's normal and two
    tangents (its friction cone)."""
    from tooluse.statics.socp import contact_basis

    pts = np.asarray(points, dtype=float)
    lead = pts.shape[:-2]
    pts = pts.reshape(*lead, len(reaction.contacts), 3)
    cols, blocks = [], []
    if reaction.bilateral is not None:
        b = reaction.bilateral.columns()
        cols.append(np.broadcast_to(b, (*lead, *b.shape)))
        blocks.append(("free", cols[-1].shape[-1], 0.0))
    for i, c in enumerate(reaction.contacts):
        d = contact_basis(c.normal)  # (3, 3): columns n, t1, t2
        m = np.cross(pts[..., i, None, :], d.T)  # (..., 3 columns, 3): p x d_j
        cols.append(np.concatenate([np.broadcast_to(d, (*lead, 3, 3)),
                                    np.swapaxes(m, -1, -2)], axis=-2))
        blocks.append(("friction", 3, float(c.friction_coefficient)))
    return np.concatenate(cols, axis=-1), blocks


def holds_alone(reaction: ReactionSpec, work: np.ndarray, points: list[np.ndarray]) -> bool:
    """Whether ``reaction`` balances the work wrench ``work`` (6,) (start axes about the start
    frame's origin) with no hand, at every set of contact points in ``points`` (one (c, 3)
    array per waypoint, start frame): then it leaves nothing for the hand."""
    from tooluse.statics.socp import Block, Hand, solve

    for pts in points:
        R, blocks = reaction_columns(reaction, pts)
        sol = solve("scale", Hand("none"), np.zeros(6), work, R[None],
                    tuple(Block(*b) for b in blocks))  # type: ignore[arg-type]
        if sol.value[0] < 1.0:
            return False
    return True
