"""Building blocks shared by every spec model: strict base, poses, intervals, TSRs.

All lengths are metres, angles radians, forces newtons, torques newton-metres, masses kilograms.
"""

from __future__ import annotations

import functools
import types
import typing
from collections.abc import Sequence
from typing import Annotated, Any

import numpy as np
from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Field,
    field_validator,
    model_validator,
)

from tooluse.geometry.se3 import make_pose, quat_xyzw_to_matrix, rpy_to_matrix
from tooluse.geometry.tsr import Tsr

__all__ = [
    "TSR",
    "Identifier",
    "MeshRef",
    "Pose",
    "StrictModel",
    "Vec3",
    "require_distinct",
]


def require_distinct(names: Sequence[str]) -> None:
    """Raise ValueError naming the names that occur more than once (for a field validator of a
    list, so the error is located at that list)."""
    dupes = sorted({n for n in names if names.count(n) > 1})
    if dupes:
        raise ValueError(f"expected distinct names, got {', '.join(dupes)} twice")


def _numeric(tp: Any) -> str | None:
    """``"scalar"`` when values of annotation ``tp`` are numbers (int or float, however
    constrained), ``"items"`` when they are containers whose leaves are, else None."""
    while typing.get_origin(tp) is Annotated:
        tp = typing.get_args(tp)[0]
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        kinds = {_numeric(a) for a in typing.get_args(tp) if a is not type(None)}
        return kinds.pop() if len(kinds) == 1 else None
    if tp in (float, int):
        return "scalar"
    if origin in (list, tuple):
        args = [a for a in typing.get_args(tp) if a is not Ellipsis]
        return "items" if args and all(_numeric(a) for a in args) else None
    if origin is dict:
        args = typing.get_args(tp)
        return "items" if len(args) == 2 and _numeric(args[1]) else None
    return None


class _Rejected:
    """Stands in for a boolean or string given where a number goes, so that the field's own
    validation fails at its exact place (``wrench[1]``) and says what was given."""

    def __init__(self, value: bool | str) -> None:
        self.value = value

    def __repr__(self) -> str:
        if isinstance(self.value, bool):
            return f"the boolean {str(self.value).lower()}"
        return f"the string {self.value!r} (numbers are written unquoted)"


def _reject_non_numbers(value: Any) -> Any:
    """``value`` with every boolean or string leaf replaced by a :class:`_Rejected` (pydantic's
    lax mode would turn ``true`` into 1.0 and parse ``"0.08"``)."""
    if isinstance(value, bool | str):
        return _Rejected(value)
    if isinstance(value, list | tuple):
        return [_reject_non_numbers(v) for v in value]
    if isinstance(value, dict):
        return {k: _reject_non_numbers(v) for k, v in value.items()}
    return value


@functools.cache
def _numeric_fields(cls: type[BaseModel]) -> tuple[tuple[str, str | None], ...]:
    """(name, alias) of the fields of ``cls`` whose values are numbers (computed once per
    model class: every spec model validates through it)."""
    return tuple((name, f.alias) for name, f in cls.model_fields.items()
                 if _numeric(f.annotation) is not None)


class StrictModel(BaseModel):
    """Base of every spec model: unknown keys are errors, values are immutable, and numbers
    are numbers: no NaN or infinity, no booleans or strings where a number goes."""

    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True,
                              allow_inf_nan=False)

    @model_validator(mode="before")
    @classmethod
    def _numbers_are_numbers(cls, data: Any) -> Any:
        if not isinstance(data, dict):
            return data
        out = None
        for name, alias in _numeric_fields(cls):
            key = alias if alias in data else name
            if key in data:
                fixed = _reject_non_numbers(data[key])
                if fixed is not data[key]:
                    out = out if out is not None else dict(data)
                    out[key] = fixed
        return data if out is None else out


Vec3 = Annotated[tuple[float, float, float], Field(description="three numbers [x, y, z]")]
Identifier = Annotated[
    str,
    Field(pattern=r"^[A-Za-z_][A-Za-z0-9_\-]*$", description="a name: letters, digits, _ and -"),
]

MESH_SUFFIXES = (".stl", ".obj")
"""The mesh files a spec may name: what PyBullet's mesh shapes and trimesh both read."""


def _mesh_suffix(ref: str) -> str:
    if not ref.lower().endswith(MESH_SUFFIXES):
        raise ValueError(f"expected an .stl or .obj file, got {ref!r}")
    return ref


MeshRef = Annotated[str, AfterValidator(_mesh_suffix)]
"""A spec's mesh field: a file ending in .stl or .obj (checked at its own line)."""

BOUND_ROWS = ("x", "y", "z", "roll", "pitch", "yaw")


class Pose(StrictModel):
    """A rigid transform: translation ``xyz`` (m) and rotation as ``rpy`` (rad) or ``quat_xyzw``.

    Roll-pitch-yaw are fixed-axis X-Y-Z angles, ``R = Rz(yaw) Ry(pitch) Rx(roll)``. Give at most
    one of ``rpy`` and ``quat_xyzw``; with neither the rotation is the identity.
    """

    xyz: Vec3 = Field((0.0, 0.0, 0.0), description="translation [x, y, z], m")
    rpy: Vec3 | None = Field(None, description="fixed-axis roll, pitch, yaw, rad")
    quat_xyzw: tuple[float, float, float, float] | None = Field(
        None, description="unit quaternion [x, y, z, w] (normalised on load)"
    )

    @model_validator(mode="after")
    def _one_rotation(self) -> Pose:
        if self.rpy is not None and self.quat_xyzw is not None:
            raise ValueError("give either rpy or quat_xyzw, not both")
        if self.quat_xyzw is not None and float(np.linalg.norm(self.quat_xyzw)) < 1e-9:
            raise ValueError("quat_xyzw must not be the zero quaternion")
        return self

    def matrix(self) -> np.ndarray:
        """The 4x4 homogeneous matrix of this pose."""
        if self.quat_xyzw is not None:
            R = quat_xyzw_to_matrix(self.quat_xyzw)
        elif self.rpy is not None:
            R = rpy_to_matrix(self.rpy)
        else:
            R = np.eye(3)
        return make_pose(self.xyz, R)


IDENTITY = Pose()


class TSR(StrictModel):
    """A Task Space Region (Berenson et al. 2009).

    Poses of frame e relative to the reference frame r are ``T_r_e = T0_w @ B(d) @ Tw_e`` where
    ``B(d)`` is the pose of the displacement ``d = [x, y, z, roll, pitch, yaw]`` drawn from the
    bounds ``Bw`` (metres and radians, expressed in frame w). In a chain, each TSR's e frame is
    the reference frame of the next.
    """

    T0_w: Pose = Field(IDENTITY, description="pose of the TSR frame w in the reference frame")
    Tw_e: Pose = Field(IDENTITY, description="pose of the end frame e in frame w")
    Bw: tuple[
        tuple[float, float],
        tuple[float, float],
        tuple[float, float],
        tuple[float, float],
        tuple[float, float],
        tuple[float, float],
    ] = Field(
        ((0.0, 0.0),) * 6,
        description=(
            "bounds [lower, upper] on x, y, z (m) and roll, pitch, yaw (rad) in frame w; "
            "six rows; lower <= upper"
        ),
    )

    @field_validator("Bw")
    @classmethod
    def _ordered(cls, rows: tuple[tuple[float, float], ...]) -> tuple[tuple[float, float], ...]:
        for i, (lo, hi) in enumerate(rows):
            if lo > hi:
                raise ValueError(
                    f"row {i} ({BOUND_ROWS[i]}): expected lower <= upper, got [{lo}, {hi}]"
                )
            if i >= 3 and (hi - lo) > 2 * np.pi + 1e-9:
                raise ValueError(
                    f"row {i} ({BOUND_ROWS[i]}): expected a range of at most 2*pi rad, "
                    f"got [{lo}, {hi}]"
                )
        return rows

    def to_geometry(self) -> Tsr:
        """The geometry-layer :class:`~tooluse.geometry.tsr.Tsr` of this TSR (4x4 matrices,
        a (6, 2) bounds array)."""
        return Tsr(self.T0_w.matrix(), self.Tw_e.matrix(), np.array(self.Bw, dtype=float))
