"""An independent referee of tooluse plans (plan.json) that shares no code with tooluse.

It reads only what a plan names: plan.json, the task, robot, tool and scene YAML, the URDF and
the STL files. Everything else it computes itself, from the rules in docs/spec-reference.md
and docs/architecture.md: frames, tool paths, allowed contacts, forward kinematics and
distances in its own PyBullet world, torques, the discrete Fréchet distance. It imports only
numpy, pybullet, pybullet_data, pyyaml, trimesh and the standard library (a test checks this).

Conventions: ``T_a_b`` is the 4x4 pose of frame b in frame a; world z is up and gravity is
-9.81 m/s² along z; roll-pitch-yaw are fixed-axis, ``R = Rz(yaw) Ry(pitch) Rx(roll)``;
quaternions are xyzw; units are SI. A task wrench ``[f, m]`` is what the part exerts on the
tool, at the action frame's origin.

Geometry: the robot's links are PyBullet's convex hulls of the URDF collision meshes. Fixtures
are exact static triangle meshes (GEOM_FORCE_CONCAVE_TRIMESH; the spec's ``convex_hull`` hint is
ignored), and boxes and cylinders are primitives. The tool is an *exact* convex decomposition of
its STL: the solid leaves of a BSP tree over the mesh's face planes (their volumes sum to the
STL's to 1e-10). V-HACD was too slow and too loose for this: for the knife, at resolution 1e6 it
took 150 s and its hulls exceed the mesh by 5.9 % of its volume; at 1e5 it took 8 s and the
excess was 25 %. PyBullet reports distances between shapes inflated by a collision margin, so
the referee measures each body's margin and adds it back to every distance. Mesh fixtures are
surfaces, so a body wholly inside one without touching its surface goes unseen. With at most
0.005 rad per step (a few mm at the tool), a body gets inside only by crossing the surface at
some sample, unless it is thinner than one step.

Command line: ``python -m tests.referee plan1.json plan2.json ...`` prints one JSON object.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import sys
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pybullet as p
import pybullet_data
import trimesh
import trimesh.transformations as tf
import yaml

__all__ = ["PENETRATION_TOL_M", "RefereeWorld", "Specs", "expected_roles", "frechet", "in_tsr",
           "load_specs", "referee", "tool_parts", "tool_path_poses"]

# A contact that is not allowed is a problem only when it is deeper than this. PyBullet
# computes contacts in float32 (about 1e-7 m at 1 m, and worse through GJK/EPA), and a resting
# tool sits on its holder's floor at distance 0 (the 0.1 mm rest tolerance). 0.1 mm keeps
# that noise out and still catches real collisions.
PENETRATION_TOL_M = 1e-4
STEP_RAD = 0.005  # joint-space sampling step (max-norm), as the plan format's Fréchet figure
QUERY_M = 1e-3  # getClosestPoints threshold (reported distance)
ROT_M_PER_RAD = 0.1  # pose metric: sqrt(|dp|^2 + (0.1 m/rad * angle)^2)
GRAVITY = 9.81  # m/s^2 along world -z (docs/architecture.md, "Frames and conventions")
JOIN_TOL_RAD = 1e-9
TOOL_ROW_TOL_M = 1e-6  # the plan's tool_xyz_qxyzw rows against the referee's FK (m, rad)
STRAIGHT_TOL_M = 1e-3  # a straight segment stays this close (pose metric) to its line
GRASP_TOL_M = 1e-4  # the hand at 'grasp' is this close (pose metric) to the grasp at rest
TSR_TOL = 1e-6
CACHE = Path(tempfile.gettempdir()) / "tooluse_referee"
_EPS = 1e-7  # BSP: a vertex this close to a plane (mesh units, mm) is on it

Pairs = set[frozenset[str]]


# ---------------------------------------------------------------- SE(3) on numpy arrays
def rpy_matrix(rpy: Any) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll): trimesh's static-axes 'sxyz' Euler angles."""
    return tf.euler_matrix(*(float(v) for v in rpy), "sxyz")[:3, :3]


def quat_matrix(q: Any) -> np.ndarray:
    """Rotation matrix of a quaternion [x, y, z, w], normalised here."""
    q = np.asarray(q, float) / np.linalg.norm(q)
    return np.array(p.getMatrixFromQuaternion(q.tolist())).reshape(3, 3)


def matrix_quat(R: np.ndarray) -> list[float]:
    """Quaternion [x, y, z, w] of a rotation matrix."""
    w, x, y, z = tf.quaternion_from_matrix(R)
    return [float(x), float(y), float(z), float(w)]


def make_pose(xyz: Any, R: Any | None = None) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = np.asarray(xyz, float)
    if R is not None:
        T[:3, :3] = R
    return T


def yaml_pose(d: dict[str, Any] | None) -> np.ndarray:
    """A spec pose ``{xyz, rpy | quat_xyzw}`` as a 4x4 matrix; the identity when absent."""
    d = d or {}
    R = quat_matrix(d["quat_xyzw"]) if d.get("quat_xyzw") is not None else \
        rpy_matrix(d["rpy"]) if d.get("rpy") is not None else np.eye(3)
    return make_pose(d.get("xyz", [0.0, 0.0, 0.0]), R)


def inv(T: np.ndarray) -> np.ndarray:
    return make_pose(-T[:3, :3].T @ T[:3, 3], T[:3, :3].T)


def axis_angle(axis: Any, angle: float) -> np.ndarray:
    return tf.rotation_matrix(angle, np.asarray(axis, float))[:3, :3]


def rot_angle(R: np.ndarray) -> float:
    """Rotation angle of R in [0, pi], accurate near 0."""
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) / 2
    return math.atan2(float(np.linalg.norm(w)), (np.trace(R) - 1) / 2)


def pose_distance(A: np.ndarray, B: np.ndarray) -> float:
    """Pose metric: sqrt(|p_A - p_B|^2 + (0.1 m/rad * angle(R_A^T R_B))^2), m."""
    return math.hypot(float(np.linalg.norm(A[:3, 3] - B[:3, 3])),
                      ROT_M_PER_RAD * rot_angle(A[:3, :3].T @ B[:3, :3]))


def interpolate(A: np.ndarray, B: np.ndarray, s: float) -> np.ndarray:
    """Positions interpolated linearly and rotations by slerp, at parameter s in [0, 1]."""
    q = tf.quaternion_slerp(tf.quaternion_from_matrix(A), tf.quaternion_from_matrix(B), s)
    return make_pose((1 - s) * A[:3, 3] + s * B[:3, 3], tf.quaternion_matrix(q)[:3, :3])


def in_tsr(tsr: dict[str, Any], T_ref_e: np.ndarray) -> bool:
    """Whether T_ref_e = T0_w @ B(d) @ Tw_e for some d within the bounds Bw (angles mod 2 pi).
    Both roll-pitch-yaw solutions of B are tried."""
    B = inv(yaml_pose(tsr.get("T0_w"))) @ T_ref_e @ inv(yaml_pose(tsr.get("Tw_e")))
    Bw = np.asarray(tsr.get("Bw", [[0.0, 0.0]] * 6), float)
    if np.any(B[:3, 3] < Bw[:3, 0] - TSR_TOL) or np.any(B[:3, 3] > Bw[:3, 1] + TSR_TOL):
        return False
    r, pi, y = tf.euler_from_matrix(B, "sxyz")
    for rpy in (np.array([r, pi, y]), np.array([r + math.pi, math.pi - pi, y + math.pi])):
        lo = Bw[3:, 0]
        if np.all(lo + np.mod(rpy - lo + TSR_TOL, 2 * math.pi) - TSR_TOL <= Bw[3:, 1] + TSR_TOL):
            return True
    return False


# ---------------------------------------------------------------- specs
def resolve_data_path(ref: str, base: Path) -> Path:
    """``pybullet_data:<path>`` in PyBullet's data directory, else ``ref`` relative to ``base``
    (or absolute)."""
    if ref.startswith("pybullet_data:"):
        return Path(pybullet_data.getDataPath()) / ref.split(":", 1)[1]
    return (base / ref).resolve()


@dataclass
class Specs:
    """The four spec files of a task as plain YAML data, and every file the referee reads."""

    task: dict[str, Any]
    robot: dict[str, Any]
    tool: dict[str, Any]
    scene: dict[str, Any]
    files: dict[str, Path] = field(default_factory=dict)  # role -> path

    @property
    def planner(self) -> dict[str, Any]:
        return self.task.get("planner") or {}

    def fixture(self, name: str) -> dict[str, Any]:
        return next(f for f in self.scene["fixtures"] if f["name"] == name)

    def frame(self, ref: str) -> np.ndarray:
        """World pose of ``<fixture>`` or ``<fixture>.<frame>`` (frames in the fixture frame)."""
        name, _, frame = ref.partition(".")
        T = yaml_pose(self.fixture(name).get("pose"))
        return T @ yaml_pose(self.fixture(name)["frames"][frame]) if frame else T

    def rest_pose(self) -> np.ndarray:
        """T_world_tool at rest: ``tool_rest.pose`` in the frame of its fixture."""
        return self.frame(self.scene["tool_rest"]["fixture"]) @ yaml_pose(
            self.scene["tool_rest"]["pose"])

    def action_frame(self) -> np.ndarray:
        """T_tool_action of the task's ``tool_start.action_frame``."""
        name = self.task["tool_start"]["action_frame"]
        return yaml_pose(self.tool["action_frames"][name]["pose"])


def load_specs(task_file: Path, robot_file: Path | None = None) -> Specs:
    """Read a task and the robot, tool and scene it names (``robot_file``: the robot that
    replaced the task's, as a plan records it). A name resolves to
    ``<task dir>/<kind>s/<name>.yaml``; a value ending in .yaml is a path relative to the
    task file."""
    task_file = Path(task_file).resolve()
    files, data = {"task": task_file}, {"task": yaml.safe_load(task_file.read_text())}
    for kind in ("robot", "tool", "scene"):
        ref = str(data["task"][kind])
        path = task_file.parent / (ref if ref.endswith(".yaml") else f"{kind}s/{ref}.yaml")
        if kind == "robot" and robot_file is not None:
            path = Path(robot_file)
        files[kind] = path.resolve()
        data[kind] = yaml.safe_load(files[kind].read_text())
    specs = Specs(data["task"], data["robot"], data["tool"], data["scene"], files)
    files["urdf"] = resolve_data_path(specs.robot["urdf"], files["robot"].parent)
    files["tool_mesh"] = resolve_data_path(specs.tool["mesh"], files["tool"].parent)
    for fx in specs.scene["fixtures"]:
        if fx["shape"]["type"] == "mesh":
            files[f"fixture_mesh:{fx['name']}"] = resolve_data_path(
                fx["shape"]["mesh"], files["scene"].parent)
    return specs


def tool_path_poses(tp: dict[str, Any]) -> np.ndarray:
    """(n, 4, 4): T_start_action(i), the waypoints of the action frame relative to its pose at
    the start of the path, for the path types of docs/spec-reference.md."""
    kind, steps = tp["type"], int(tp.get("steps", 10))
    if kind == "waypoints":
        return np.stack([yaml_pose(w) for w in tp["waypoints"]])
    out = []
    for s in np.linspace(0.0, 1.0, steps + 1):
        if kind == "line":
            d = np.asarray(tp["direction"], float)
            out.append(make_pose(s * tp["length_m"] * d / np.linalg.norm(d)))
            continue
        a = np.asarray(tp["axis"], float) / np.linalg.norm(tp["axis"])
        R = axis_angle(a, s * tp["angle_rad"])
        if kind in ("screw", "arc"):  # turn about the line through `point`, advance along it
            c = np.asarray(tp.get("point", [0.0, 0.0, 0.0]), float)
            advance = tp.get("pitch_m", 0.0) * tp["angle_rad"] / (2 * math.pi)
            out.append(make_pose(c - R @ c + s * advance * a, R))
        elif kind == "roll":  # turn about the centre, which moves so the contact point stays
            c = np.asarray(tp["center"], float)
            radial = np.asarray(tp["contact"], float) - c
            radial -= a * (a @ radial)
            rho = float(np.linalg.norm(radial))
            theta = s * tp["angle_rad"]
            out.append(make_pose(c - R @ c - theta * rho * np.cross(a, radial / rho), R))
        else:
            raise ValueError(f"unknown tool path type {kind!r}")
    return np.stack(out)


@dataclass
class Urdf:
    """What the referee needs of a URDF: joints (type, parent, child, lower, upper, effort),
    each link's collision meshes (T_link_collision, file, scale) and the links that have
    collision geometry of any kind."""

    joints: dict[str, dict[str, Any]]
    collision: dict[str, list[tuple[np.ndarray, Path, np.ndarray]]]
    solid: set[str]

    @staticmethod
    def read(path: Path) -> Urdf:
        root = ET.parse(path).getroot()
        joints = {}
        for j in root.findall("joint"):  # the robot's own, not <transmission>'s
            lim = j.find("limit")
            joints[j.get("name")] = {"type": j.get("type"), "parent": j.find("parent").get(
                "link"), "child": j.find("child").get("link"), **({k: float(lim.get(k)) for k in (
                    "lower", "upper", "effort") if lim.get(k)} if lim is not None else {})}
        collision: dict[str, list[tuple[np.ndarray, Path, np.ndarray]]] = {}
        for link in root.iter("link"):
            collision[link.get("name")] = shapes = []
            for col in link.iter("collision"):
                o, mesh = col.find("origin"), col.find("geometry/mesh")
                xyz, rpy = (o.get(k, "0 0 0") if o is not None else "0 0 0" for k in ("xyz", "rpy"))
                if mesh is not None:  # package://x resolves to x next to the URDF, as PyBullet's
                    shapes.append((make_pose([float(v) for v in xyz.split()], rpy_matrix(
                        [float(v) for v in rpy.split()])), path.parent / mesh.get(
                        "filename").replace("package://", ""), np.array(
                        [float(v) for v in mesh.get("scale", "1 1 1").split()])))
        solid = {link.get("name") for link in root.iter("link") if link.find("collision")
                 is not None}
        return Urdf(joints, collision, solid)


# ---------------------------------------------------------------- exact convex decomposition
def _split(v: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The parts of convex polygon v (k, 3) with s >= 0 and with s <= 0, where s are the
    signed distances of its vertices from a plane."""
    front, back = [], []
    for k in range(len(v)):
        a, b, sa, sb = v[k], v[(k + 1) % len(v)], s[k], s[(k + 1) % len(v)]
        if sa >= -_EPS:
            front.append(a)
        if sa <= _EPS:
            back.append(a)
        if (sa > _EPS and sb < -_EPS) or (sa < -_EPS and sb > _EPS):
            front.append(a + (b - a) * (sa / (sa - sb)))
            back.append(front[-1])
    return np.array(front), np.array(back)


def convex_cells(V: np.ndarray, F: np.ndarray) -> list[np.ndarray]:
    """Exact convex decomposition of a closed mesh wound outward: the solid leaves of a
    solid-leaf BSP tree over its face planes (a cell whose back list is empty is inside, one
    whose front list is empty is outside). Returns each cell's vertices."""
    tri = V[F]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    n /= np.linalg.norm(n, axis=1)[:, None]
    d = np.einsum("ij,ij->i", n, tri[:, 0])
    planes: list[int] = []  # the first face of each distinct plane
    pid = []
    for i in range(len(F)):
        j = next((j for j, f in enumerate(planes) if n[f] @ n[i] > 1 - 1e-9
                  and abs(d[f] - d[i]) < 1e-6), None)
        if j is None:
            planes.append(i)
        pid.append(len(planes) - 1 if j is None else j)
    N, D = n[planes], d[planes]
    leaves, stack = [], [([(tri[i], pid[i]) for i in range(len(F))], [])]
    while stack:
        polys, halfspaces = stack.pop()
        cand = np.array(sorted({c for _, c in polys}))
        S = np.concatenate([v for v, _ in polys]) @ N[cand].T - D[cand]
        starts = np.cumsum([0] + [len(v) for v, _ in polys])[:-1]
        hi, lo = np.maximum.reduceat(S, starts), np.minimum.reduceat(S, starts)
        score = 8 * ((hi > _EPS) & (lo < -_EPS)).sum(0) + np.abs(
            ((lo >= -_EPS) & (hi > _EPS)).sum(0) - ((hi <= _EPS) & (lo < -_EPS)).sum(0))
        c = int(cand[np.argmin(score)])  # few splits, then balance
        front, back = [], []
        for v, q in polys:
            s = v @ N[c] - D[c]
            if q == c or (s.max() <= _EPS and s.min() >= -_EPS):
                continue  # on the splitting plane
            if s.max() > _EPS and s.min() < -_EPS:
                fv, bv = _split(v, s)
                front.append((fv, q))
                back.append((bv, q))
            else:
                (front if s.max() > _EPS else back).append((v, q))
        if front:
            stack.append((front, [*halfspaces, (-N[c], -D[c])]))
        inside = [*halfspaces, (N[c], D[c])]  # n.x <= d
        if back:
            stack.append((back, inside))
        else:
            leaves.append(inside)
    cells = (_clip_box(h, V.min(0) - 1, V.max(0) + 1) for h in leaves)
    return [c for c in cells if c is not None]


def _clip_box(halfspaces: list[tuple[np.ndarray, float]], lo: np.ndarray, hi: np.ndarray
              ) -> np.ndarray | None:
    """Vertices of {x in the box [lo, hi]: n.x <= d for every (n, d)}, by clipping the box's
    face polygons one plane at a time and closing each cut with its cap polygon."""
    c = np.array(list(itertools.product(*zip(lo, hi, strict=True))))
    polys = [c[f] for f in ([0, 1, 3, 2], [4, 5, 7, 6], [0, 1, 5, 4], [2, 3, 7, 6],
                            [0, 2, 6, 4], [1, 3, 7, 5])]
    for n, d in halfspaces:
        kept, cap = [], []
        for v in polys:
            s = v @ n - d
            part = v if s.max() <= _EPS else _split(v, s)[1] if s.min() < -_EPS else v
            if s.max() <= _EPS or s.min() < -_EPS:
                kept.append(part)
            cap.extend(part[np.abs(part @ n - d) <= _EPS])
        if len(cap) >= 3:
            cap_a = np.unique(np.round(np.array(cap), 9), axis=0)
            r = cap_a - cap_a.mean(0)
            u = r[np.argmax(np.linalg.norm(r, axis=1))]
            kept.append(cap_a[np.argsort(np.arctan2(r @ np.cross(n, u), r @ u))])
        polys = [v for v in kept if len(v) >= 3]
        if not polys:
            return None
    return np.unique(np.round(np.concatenate(polys), 9), axis=0)


def winding_numbers(V: np.ndarray, F: np.ndarray, P: np.ndarray) -> np.ndarray:
    """Generalised winding number of the closed mesh (V, F) at points P: 1 inside, 0 outside."""
    A, B, C = (V[F[:, k]][None] - P[:, None] for k in range(3))
    la, lb, lc = (np.linalg.norm(X, axis=2) for X in (A, B, C))

    def dot(X: np.ndarray, Y: np.ndarray) -> np.ndarray:
        return np.einsum("pij,pij->pi", X, Y)

    den = la * lb * lc + dot(A, B) * lc + dot(A, C) * lb + dot(B, C) * la
    return 2 * np.arctan2(dot(A, np.cross(B, C)), den).sum(1) / (4 * math.pi)


def tool_parts(stl: Path) -> tuple[Path, dict[str, Any]]:
    """The tool's exact convex cells as a multi-object OBJ (mesh units; PyBullet makes a
    compound of one convex hull per object) and figures of their fidelity. Cached in CACHE
    under the STL's SHA-256."""
    key = hashlib.sha256(stl.read_bytes()).hexdigest()
    obj, info = CACHE / f"{key}-bsp1.obj", CACHE / f"{key}-bsp1.json"
    if obj.exists() and info.exists():
        return obj, json.loads(info.read_text())
    mesh = trimesh.load_mesh(stl)
    V, F = np.asarray(mesh.vertices, float), np.asarray(mesh.faces)
    hulls = [trimesh.convex.convex_hull(c) for c in convex_cells(V, F)]
    lines, base = [], 1
    for i, h in enumerate(hulls):
        lines += [f"o cell{i}"] + [f"v {x:.9f} {y:.9f} {z:.9f}" for x, y, z in h.vertices]
        lines += [f"f {a + base} {b + base} {c + base}" for a, b, c in h.faces]
        base += len(h.vertices)
    inside = winding_numbers(V, F, np.array([h.center_mass for h in hulls]))
    fidelity = {"surface": "exact convex decomposition of the STL (solid-leaf BSP cells)",
                "cells": len(hulls), "stl_volume_m3": float(mesh.volume) * 1e-9,
                "cells_volume_over_stl": float(sum(h.volume for h in hulls) / mesh.volume),
                "cells_with_centroid_outside_stl": int((inside < 0.5).sum())}
    CACHE.mkdir(parents=True, exist_ok=True)
    tmp = obj.with_name(f"{obj.name}.{id(lines)}.tmp")
    tmp.write_text("\n".join(lines) + "\n")
    tmp.replace(obj)  # atomic: concurrent referees see a whole file or none
    info.write_text(json.dumps(fidelity))
    return obj, fidelity


# ---------------------------------------------------------------- the referee's world
class RefereeWorld:
    """One PyBullet DIRECT client with the robot at its base pose, the fixtures and the tool.

    :meth:`distances` returns true distances: PyBullet reports shapes inflated by their
    collision margin, and the margin of each body, measured on loading, is added back.
    """

    def __init__(self, specs: Specs) -> None:
        self.specs, self.c = specs, p.connect(p.DIRECT)
        c, robot = self.c, specs.robot
        p.setGravity(0, 0, -GRAVITY, physicsClientId=c)
        self.urdf = Urdf.read(specs.files["urdf"])
        T = yaml_pose(robot.get("base_pose"))
        self.robot = p.loadURDF(str(specs.files["urdf"]), T[:3, 3].tolist(), matrix_quat(
            T[:3, :3]), useFixedBase=True, physicsClientId=c)
        self.link_names = {-1: p.getBodyInfo(self.robot, physicsClientId=c)[0].decode()}
        joints, self.dof = {}, []  # dof: every movable joint, as dynamics and Jacobians take
        for j in range(p.getNumJoints(self.robot, physicsClientId=c)):
            info = p.getJointInfo(self.robot, j, physicsClientId=c)
            joints[info[1].decode()], self.link_names[j] = j, info[12].decode()
            if info[2] != p.JOINT_FIXED:
                self.dof.append(j)
        self.link_index = {v: k for k, v in self.link_names.items()}
        self.arm = [joints[n] for n in robot["arm_joints"]]
        self.fingers = [joints[n] for n in robot["gripper"]["finger_joints"]]
        grip = robot["gripper"]
        self.finger_links = sorted(grip.get("pad_links") or [self.link_names[j]
                                                              for j in self.fingers])
        self.opening_map = grip.get("opening", {"kind": "prismatic"})
        self.ee = self.link_index[robot["end_effector_link"]]
        self.T_link_ee = yaml_pose(robot.get("end_effector_offset"))  # the grasp frame (TCP)
        self.fixtures: dict[str, int] = {}
        for fx in specs.scene["fixtures"]:
            shape, T = fx["shape"], yaml_pose(fx.get("pose"))
            if shape["type"] == "box":
                kw: dict[str, Any] = {"shapeType": p.GEOM_BOX,
                                      "halfExtents": [s / 2 for s in shape["size_m"]]}
            elif shape["type"] == "cylinder":
                kw = {"shapeType": p.GEOM_CYLINDER, "radius": shape["radius_m"],
                      "height": shape["length_m"]}
            else:
                kw = {"shapeType": p.GEOM_MESH, "meshScale": [shape.get("scale", 0.001)] * 3,
                      "fileName": str(specs.files[f"fixture_mesh:{fx['name']}"]),
                      "flags": p.GEOM_FORCE_CONCAVE_TRIMESH}
            self.fixtures[fx["name"]] = p.createMultiBody(
                0, p.createCollisionShape(**kw, physicsClientId=c), basePosition=T[
                    :3, 3].tolist(), baseOrientation=matrix_quat(T[:3, :3]), physicsClientId=c)
        obj, self.tool_fidelity = tool_parts(specs.files["tool_mesh"])
        self.tool = p.createMultiBody(0, p.createCollisionShape(
            p.GEOM_MESH, fileName=str(obj), meshScale=[specs.tool.get("mesh_scale", 0.001)] * 3,
            physicsClientId=c), physicsClientId=c)
        self.body_names = {self.tool: "tool", **{b: n for n, b in self.fixtures.items()}}
        self.set_state(robot["start_configuration"], robot["gripper"]["max_opening_m"], None)
        self.link_margins = {f"robot.{n}": self._margin(self.robot, i) for i, n in
                             self.link_names.items() if self.urdf.collision.get(n)}
        # PyBullet gives every convex hull the same margin; links measuring a little less than
        # the largest (up to ~0.03 mm, tilted links) show how exact its hull distances are.
        self.margins = {"robot": max(self.link_margins.values()),
                        "tool": self._margin(self.tool, None),
                        **{n: self._margin(b, None) for n, b in self.fixtures.items()}}
        self.self_pairs = self._self_pairs()

    def close(self) -> None:
        p.disconnect(self.c)

    def set_state(self, q: Any, opening: float, T_tool_ee: np.ndarray | None) -> np.ndarray:
        """Arm joints at q (rad), the finger joints at the pads ``opening`` apart (prismatic
        fingers: each at opening / n; a table: each joint linear between the rows around the
        opening), the tool in the hand at T_tool_ee, or at rest when None. Returns
        T_world_ee."""
        for j, v in zip(self.arm, q, strict=True):
            p.resetJointState(self.robot, j, float(v), physicsClientId=self.c)
        if self.opening_map["kind"] == "table":
            rows = self.opening_map["rows"]
            widths = [r["opening_m"] for r in rows]
            values = [float(np.interp(opening, widths, [r["positions"][k] for r in rows]))
                      for k in range(len(self.fingers))]
        else:
            values = [opening / len(self.fingers)] * len(self.fingers)
        for j, v in zip(self.fingers, values, strict=True):
            p.resetJointState(self.robot, j, v, physicsClientId=self.c)
        T_ee = self.link_pose(self.ee) @ self.T_link_ee
        T = self.specs.rest_pose() if T_tool_ee is None else T_ee @ inv(T_tool_ee)
        self.T_world_tool = T
        p.resetBasePositionAndOrientation(self.tool, T[:3, 3].tolist(), matrix_quat(T[:3, :3]),
                                          physicsClientId=self.c)
        return T_ee

    def link_pose(self, link: int) -> np.ndarray:
        """World pose of a robot link's URDF frame (getLinkState with forward kinematics)."""
        s = p.getLinkState(self.robot, link, computeForwardKinematics=1, physicsClientId=self.c)
        return make_pose(s[4], quat_matrix(s[5]))

    def _lowest(self, body: int, link: int | None) -> np.ndarray:
        """The world point of a body's collision geometry with the least z (vertices of its
        meshes; box corners; cylinder rims sampled every 0.5 degree)."""
        if link is not None:
            T = self.link_pose(link) if link >= 0 else yaml_pose(self.specs.robot.get(
                "base_pose"))
            pts = [(T @ Tc, trimesh.load_mesh(f, force="mesh").vertices * s)
                   for Tc, f, s in self.urdf.collision[self.link_names[link]]]
        elif body == self.tool:
            pts = [(self.T_world_tool, trimesh.load_mesh(self.specs.files["tool_mesh"]).vertices
                    * self.specs.tool.get("mesh_scale", 0.001))]
        else:
            fx = self.specs.fixture(self.body_names[body])
            shape = fx["shape"]
            if shape["type"] == "mesh":
                V = trimesh.load_mesh(self.specs.files[f"fixture_mesh:{fx['name']}"]).vertices \
                    * shape.get("scale", 0.001)
            elif shape["type"] == "box":
                V = np.array(list(itertools.product(*[(-s / 2, s / 2) for s in shape["size_m"]])))
            else:
                a = np.linspace(0, 2 * math.pi, 720, endpoint=False)[:, None]
                V = np.concatenate([np.c_[shape["radius_m"] * np.c_[np.cos(a), np.sin(a)],
                                          np.full_like(a, h * shape["length_m"] / 2)]
                                    for h in (-1, 1)])
            pts = [(yaml_pose(fx.get("pose")), V)]
        P = np.concatenate([V @ T[:3, :3].T + T[:3, 3] for T, V in pts])
        return P[np.argmin(P[:, 2])]

    def _margin(self, body: int, link: int | None) -> float:
        """Collision margin of a body (or robot link), m: a thin box is placed exactly 2.000 mm
        below its lowest collision vertex, and the margin is 2 mm minus the distance PyBullet
        reports."""
        x = self._lowest(body, link)
        box = p.createMultiBody(0, p.createCollisionShape(
            p.GEOM_BOX, halfExtents=[0.05, 0.05, 0.0005], physicsClientId=self.c),
            basePosition=[x[0], x[1], x[2] - 0.0025], physicsClientId=self.c)
        pts = p.getClosestPoints(body, box, 0.01, linkIndexA=-1 if link is None else link,
                                 physicsClientId=self.c)
        p.removeBody(box, physicsClientId=self.c)
        return 0.002 - min(pt[8] for pt in pts)

    def _self_pairs(self) -> list[tuple[int, int]]:
        """The robot link pairs to check: both with collision geometry, not adjacent (joined by
        a joint, possibly through links without geometry), not in allowed_collisions."""
        solid = self.urdf.solid
        parent = {j["child"]: j["parent"] for j in self.urdf.joints.values()}

        def solid_parent(link: str) -> str | None:
            up = parent.get(link)
            while up is not None and up not in solid:
                up = parent.get(up)
            return up

        allowed = _pairs(self.specs.robot.get("allowed_collisions"))
        return [(self.link_index[a], self.link_index[b]) for a, b in itertools.combinations(
            sorted(solid), 2) if solid_parent(a) != b and solid_parent(b) != a
            and frozenset((a, b)) not in allowed]

    def _name(self, body: int, link: int) -> str:
        return f"robot.{self.link_names[link]}" if body == self.robot else self.body_names[body]

    def distances(self, tool_moves: bool) -> dict[tuple[str, str], float]:
        """The least true distance (m; negative: penetration depth) of every pair of bodies
        within reach of QUERY_M: robot links against fixtures, the tool and each other (the
        pairs to check), and when ``tool_moves`` the tool against the fixtures."""
        queries = [(self.robot, b, -1, -1) for b in (*self.fixtures.values(), self.tool)]
        queries += [(self.robot, self.robot, i, j) for i, j in self.self_pairs]
        queries += [(self.tool, b, -1, -1) for b in self.fixtures.values()] if tool_moves else []
        out: dict[tuple[str, str], float] = {}
        for a, b, i, j in queries:
            kw = {"linkIndexA": i, "linkIndexB": j} if a == b else {}
            for pt in p.getClosestPoints(a, b, QUERY_M, physicsClientId=self.c, **kw):
                na, nb = self._name(a, pt[3]), self._name(b, pt[4])
                d = pt[8] + sum(self.margins["robot" if n.startswith("robot.") else n]
                                for n in (na, nb))
                key = (na, nb) if na < nb else (nb, na)
                out[key] = min(out.get(key, math.inf), d)
        return out

    def static_torques(self, loads: list[tuple[np.ndarray, np.ndarray, np.ndarray]],
                       arm_gravity: bool = True) -> np.ndarray:
        """The motor torques (N·m, arm joints) that hold the current configuration still.
        They act against gravity on the links when ``arm_gravity`` (calculateInverseDynamics
        at zero velocity and acceleration: g(q)), and against loads on bodies rigid with the
        end-effector link. Each load is (point, force, moment) in the world frame, the force
        applied at the point. Virtual work gives tau = g(q) - sum(J_v(point)^T f + J_w^T m)."""
        q = [p.getJointState(self.robot, j, physicsClientId=self.c)[0] for j in self.dof]
        zero = [0.0] * len(self.dof)
        tau = np.array(p.calculateInverseDynamics(self.robot, q, zero, zero,
                                                  physicsClientId=self.c)) if arm_gravity \
            else np.zeros(len(self.dof))
        s = p.getLinkState(self.robot, self.ee, computeForwardKinematics=1,
                           physicsClientId=self.c)
        # calculateJacobian's localPosition is a point in the URDF link frame (measured: its
        # Jacobian at 0 is the link origin's, by finite differences of FK; its guide says
        # "around its center of mass", which differs where the inertial origin is offset, as
        # on the xArm's gripper base)
        T_link = make_pose(s[4], quat_matrix(s[5]))
        for point, f, m in loads:
            local = (inv(T_link) @ np.r_[point, 1.0])[:3]
            Jv, Jw = p.calculateJacobian(self.robot, self.ee, local.tolist(), q, zero, zero,
                                         physicsClientId=self.c)
            tau -= np.asarray(Jv).T @ f + np.asarray(Jw).T @ m
        return tau[[self.dof.index(j) for j in self.arm]]

    def torque_limits(self) -> np.ndarray:
        """URDF effort of each arm joint, unless the robot's torque_limits_nm overrides it."""
        over = self.specs.robot.get("torque_limits_nm") or {}
        return np.array([over.get(n, self.urdf.joints[n]["effort"])
                         for n in self.specs.robot["arm_joints"]])


# ---------------------------------------------------------------- rules and measures
def frechet(A: list[np.ndarray], B: list[np.ndarray],
            metric: Callable[[np.ndarray, np.ndarray], float]) -> float:
    """Discrete Fréchet distance of two sequences under ``metric`` (O(mk) dynamic program)."""
    D = np.array([[metric(a, b) for b in B] for a in A])
    F = np.full(D.shape, math.inf)
    for i, j in itertools.product(range(len(A)), range(len(B))):
        prev = 0.0 if i == j == 0 else min(F[i - 1, j] if i else math.inf,
                                          F[i, j - 1] if j else math.inf,
                                          F[i - 1, j - 1] if i and j else math.inf)
        F[i, j] = max(D[i, j], prev)
    return float(F[-1, -1])


def dense(Q: np.ndarray, start: int, end: int) -> list[tuple[np.ndarray, int, float]]:
    """Configurations a + (b - a) i / n on every edge (a, b) of Q[start..end], with
    n = ceil(max|b - a| / STEP_RAD), at least 1, then Q[end]. Each comes with its edge (the
    index of a) and parameter i / n."""
    out = []
    for e in range(start, end):
        n = max(1, math.ceil(float(np.abs(Q[e + 1] - Q[e]).max()) / STEP_RAD - 1e-12))
        out += [(Q[e] + (Q[e + 1] - Q[e]) * i / n, e, i / n) for i in range(n)]
    return [*out, (Q[end], end, 0.0)]


def _pairs(raw: Any) -> Pairs:
    return {frozenset(x) for x in raw or []}


def _fmt(pairs: Pairs) -> str:
    return str(sorted(sorted(x) for x in pairs))


def _allowed(pair: tuple[str, str], allowed: Pairs) -> bool:
    """Whether a pair of bodies is allowed by name, where 'robot' stands for any robot link."""
    def names(n: str) -> list[str]:
        return [n, "robot"] if n.startswith("robot.") else [n]
    return any(frozenset((a, b)) in allowed for a in names(pair[0]) for b in names(pair[1]))


def _label_role(label: str) -> str:
    """What a segment's label says it does."""
    words = (("lift", "lift"), ("lower", "lower"), ("onto", "onto"), ("off the", "off"),
             ("approach", "approach"), ("retreat", "retreat"), ("free", "free"),
             ("tool path", "action"))
    return next((role for word, role in words if word in label.lower()), "unknown")


def expected_roles(specs: Specs) -> dict[str, dict[str, tuple[str, Pairs]]]:
    """The segments each path variable must have at its ends ('first', 'last'), and the
    action ('action'), each with the contacts it allows. The rules come from the docs: the
    action allows its stage's contacts; the straight motions onto and off the part (at
    action_start or action_end) allow their path's stage's contacts; the lift out of and the
    lowering into the holder allow (tool, holder); the approach to and the retreat from the
    grasp allow the grasp stage's contacts. Free space allows nothing."""
    sk = specs.task["skeleton"]
    stage = {v: s["name"] for s in sk["stages"] for v in s["variables"]}
    contacts = {s["name"]: _pairs(s.get("allowed_contacts")) for s in sk["stages"]}
    grasp = contacts[stage[next(v["name"] for v in sk["variables"] if v["kind"] == "grasp")]]
    holder = {frozenset(("tool", specs.scene["tool_rest"]["fixture"]))}
    out: dict[str, dict[str, tuple[str, Pairs]]] = {}
    for v in sk["variables"]:
        own = contacts[stage[v["name"]]]
        if v["kind"] == "action":
            out[v["name"]] = {"action": ("action", own)}
        if v["kind"] not in ("transit", "transfer"):
            continue
        out[v["name"]] = ends = {}
        for end, key in ((v.get("from"), "first"), (v.get("to"), "last")):
            if end == "grasp" and v["kind"] == "transit":
                ends[key] = ("retreat" if key == "first" else "approach", grasp)
            elif end == "grasp":
                ends[key] = ("lift" if key == "first" else "lower", holder)
            elif end in ("action_start", "action_end"):
                ends[key] = ("off" if key == "first" else "onto", own)
    return out


def _line_deviation(frames: list[np.ndarray], A: np.ndarray, delta: np.ndarray) -> float:
    """The worst pose-metric distance of frames from the straight motion that starts at A and
    translates by delta without turning. The first and last frames count against its ends."""
    L = float(np.linalg.norm(delta))
    u = delta / L if L > 0 else np.zeros(3)
    worst = max(pose_distance(frames[0], A),
                pose_distance(frames[-1], make_pose(A[:3, 3] + delta, A[:3, :3])))
    for T in frames:
        x = T[:3, 3] - A[:3, 3]
        t = min(max(float(x @ u), 0.0), L)
        worst = max(worst, math.hypot(float(np.linalg.norm(x - t * u)),
                                      ROT_M_PER_RAD * rot_angle(A[:3, :3].T @ T[:3, :3])))
    return worst


# ---------------------------------------------------------------- the checks
def _check_inputs(plan: dict[str, Any], problems: list[str]) -> set[Path]:
    """Every input exists with its SHA-256, and spec_sha256 is the SHA-256 over their digests.
    Returns the inputs' paths."""
    base, listed = Path(plan["task_file"]).parent, set()
    for item in plan["inputs"]:
        path = resolve_data_path(item["path"], base)
        listed.add(path.resolve())
        if not path.exists():
            problems.append(f"input {item['role']} {item['path']}: file missing")
        elif hashlib.sha256(path.read_bytes()).hexdigest() != item["sha256"]:
            problems.append(f"input {item['role']} {item['path']}: SHA-256 differs from the "
                            "plan's")
    if hashlib.sha256("".join(i["sha256"] for i in plan["inputs"]).encode()).hexdigest() != \
            plan["spec_sha256"]:
        problems.append("spec_sha256 is not the SHA-256 over the inputs' SHA-256s")
    return listed


def _check_structure(plan: dict[str, Any], specs: Specs, world: RefereeWorld,
                     problems: list[str]) -> None:
    """Paths join at their named configurations, the first at the robot's start; joint limits;
    segments cover each path; one action configuration per tool-path waypoint; the grasp in
    its family's TSR and the tool pose in tool_start's (single-TSR chains)."""
    values, robot = plan["values"], specs.robot
    if plan["arm_joints"] != robot["arm_joints"]:
        problems.append("arm_joints differ from the robot spec's")
    lo, hi = (np.array([world.urdf.joints[n][k] for n in robot["arm_joints"]])
              for k in ("lower", "upper"))
    action = next(v for v in values.values() if v["kind"] == "action")
    Qa = np.asarray(action["joint_path"], float)
    prev = np.asarray(robot["start_configuration"], float)
    named = {"start": [prev], "action_start": [Qa[0]], "action_end": [Qa[-1]]}
    for name in plan["execution_order"]:
        v = values[name]
        Q = np.asarray(v["joint_path"], float)
        if np.abs(Q[0] - prev).max() > JOIN_TOL_RAD:
            problems.append(f"{name} does not start where the robot is "
                            f"({np.abs(Q[0] - prev).max():.3g} rad away)")
        prev = Q[-1]
        if np.any(Q - lo < -1e-12) or np.any(Q - hi > 1e-12):
            problems.append(f"{name}: a configuration is outside the URDF joint limits")
        for end, q in ((v.get("from"), Q[0]), (v.get("to"), Q[-1])):
            if end:
                named.setdefault(end, []).append(q)
        segs = v["segments"]
        if segs[0]["start"] != 0 or segs[-1]["end"] != len(Q) - 1 or any(
                a["end"] != b["start"] for a, b in itertools.pairwise(segs)):
            problems.append(f"{name}: the segments do not cover the path end to end")
        if len(v["tool_xyz_qxyzw"]) != len(Q):
            problems.append(f"{name}: {len(v['tool_xyz_qxyzw'])} tool rows, {len(Q)} configs")
    held, opening = False, None  # the gripper through the execution steps
    for step in plan["execution"]:
        if step["step"] == "path":
            for seg in values[step["variable"]]["segments"]:
                if seg["held"] != held or (held and seg["gripper"]["opening_m"] != opening):
                    problems.append(f"{step['variable']} '{seg['label']}': the gripper is not as "
                                    "the execution steps leave it")
        else:
            held, opening = step["step"] == "close_gripper", step.get("opening_m")
    if [s["variable"] for s in plan["execution"] if s["step"] == "path"] != \
            plan["execution_order"]:
        problems.append("the execution steps do not run the paths in execution_order")
    problems += [f"the paths disagree on the configuration '{end}'" for end, qs in named.items()
                 if any(np.abs(q - qs[0]).max() > JOIN_TOL_RAD for q in qs)]
    n_way = len(tool_path_poses(specs.task["tool_path"]))
    if len(Qa) != n_way:
        problems.append(f"the action has {len(Qa)} configurations for {n_way} waypoints")
    grasp = next(v for v in values.values() if v["kind"] == "grasp")
    family = next((g for g in specs.task["grasp_set"] if g["name"] == grasp["family"]), None)
    T_handle_ee = inv(yaml_pose(specs.tool["handle"].get("pose"))) @ np.asarray(grasp["T_tool_ee"])
    if family is None or (len(family["chain"]) == 1
                          and not in_tsr(family["chain"][0], T_handle_ee)):
        problems.append(f"the grasp is not in the TSR of its family {grasp['family']}")
    start = specs.task["tool_start"]
    T = np.asarray(next(v for v in values.values() if v["kind"] == "tool_pose")["T_world_tool"])
    if len(start["chain"]) == 1 and not in_tsr(
            start["chain"][0], inv(specs.frame(start["relative_to"])) @ T @ specs.action_frame()):
        problems.append("the tool start pose is not in the tool_start TSR")


def referee(plan_path: Path) -> dict[str, Any]:
    """Referee one plan.json written by ``tooluse plan``. Returns a JSON-serialisable report:
    ``ok`` (no problems), ``problems``, ``deepest_penetration_m`` and ``deepest_pair`` (of
    contacts not allowed; 0 and None when there are none), ``closest_disallowed`` ([m, pair]
    within QUERY_M), the action frame's discrete Fréchet distances from the tool path
    (``worst_frechet_m_at_action_frame`` with the pose metric, and position only),
    ``peak_torque_ratio`` (max |tau|/limit over joints and action samples), the number of
    ``samples``, the plan's own figures next to them, margins and tool-surface fidelity, and
    ``detail`` (per path and segment, the deepest allowed contact per pair)."""
    plan = json.loads(Path(plan_path).read_text())
    problems: list[str] = []
    listed = _check_inputs(plan, problems)
    try:
        robot = plan.get("robot_file")
        specs = load_specs(Path(plan["task_file"]), Path(robot) if robot else None)
    except (OSError, KeyError, TypeError, yaml.YAMLError) as e:
        return {"ok": False, "problems": [*problems, f"cannot read the task's specs: {e!r}"]}
    problems += [f"the referee reads {role} {path}, which the plan's inputs omit"
                 for role, path in specs.files.items() if path.resolve() not in listed]
    if not plan["values"]:
        return {"ok": False, "problems": [*problems, "the plan has no values (not solved)"]}
    world = RefereeWorld(specs)
    try:
        _check_structure(plan, specs, world, problems)
        report = _replay(plan, specs, world, problems)
    finally:
        world.close()
    return {"ok": not problems, "problems": problems, **report, "plan": _plan_facts(plan)}


def _plan_facts(plan: dict[str, Any]) -> dict[str, Any]:
    """What the plan says of itself: task, engine, seed, planning time, commit."""
    summary, prov = plan.get("summary", {}), plan.get("provenance", {})
    return {"task": plan.get("task"), "engine": summary.get("engine"), "seed": prov.get("seed"),
            "wall_seconds": summary.get("wall_seconds"), "commit": prov.get("commit"),
            "dirty": prov.get("dirty")}


def _replay(plan: dict[str, Any], specs: Specs, world: RefereeWorld, problems: list[str]
            ) -> dict[str, Any]:
    """Replay every path densely in the referee's world: contacts, what each segment is and
    does, the tool rows, the action frame against the tool path, torques along the action."""
    values, planner, gripper = plan["values"], specs.planner, specs.robot["gripper"]
    g_name, grasp = next((n, v) for n, v in values.items() if v["kind"] == "grasp")
    T_tool_ee = np.asarray(grasp["T_tool_ee"], float)
    T_world_T = np.asarray(next(v["T_world_tool"] for v in values.values()
                                if v["kind"] == "tool_pose"), float)
    T_tool_action = specs.action_frame()
    waypoints = T_world_T @ T_tool_action @ tool_path_poses(specs.task["tool_path"])
    always = _pairs([[f"robot.{a}", f"robot.{b}"] for a, b in
                     specs.robot.get("allowed_collisions") or []])
    on_handle = _pairs([["tool", f"robot.{f}"] for f in world.finger_links])
    claimed = plan["contacts_always_allowed"]
    if _pairs(claimed["robot_self"]) != always or \
            _pairs(claimed["fingers_on_held_tool"]) != on_handle:
        problems.append("contacts_always_allowed differ from the robot spec's rules")
    world.set_state(specs.robot["start_configuration"], gripper["max_opening_m"], None)
    problems += [f"the resting tool and {b} penetrate by {-d * 1e3:.3f} mm"
                 for (a, b), d in world.distances(tool_moves=True).items()
                 if a == "tool" and not b.startswith("robot.") and d < -PENETRATION_TOL_M]
    # the straight motions: (start pose, translation) of the frame each one moves
    rest = specs.rest_pose()
    rest_ee, up = rest @ T_tool_ee, np.array([0, 0, specs.scene["tool_rest"].get("lift_m", 0.0)])
    back = -planner.get("grasp_approach_m", 0.05) * rest_ee[:3, 2]
    out0, out1 = (planner.get("tool_approach_m", 0.02) * w[:3, 2] for w in (waypoints[0],
                                                                             waypoints[-1]))
    lines = {"lift": (rest, up), "lower": (make_pose(rest[:3, 3] + up, rest[:3, :3]), -up),
             "approach": (make_pose(rest_ee[:3, 3] + back, rest_ee[:3, :3]), -back),
             "retreat": (rest_ee, back), "off": (waypoints[-1], out1),
             "onto": (make_pose(waypoints[0][:3, 3] + out0, waypoints[0][:3, :3]), -out0)}
    handle = specs.tool["handle"]
    y_handle = inv(yaml_pose(handle.get("pose")))[:3, :3] @ T_tool_ee[:3, 1]
    width = float(np.abs(y_handle) @ np.asarray(handle["size_m"], float))  # along the closing y
    level = specs.task["wrench"]["levels"][plan["wrench_level"]]
    wrench = np.asarray(level["wrench"], float)
    profile = level.get("profile") or [1.0] * len(waypoints)
    in_start = specs.task["wrench"].get("expressed_in", "start") == "start"
    thesis = specs.task["wrench"].get("reaction") in (None, "none") or \
        plan.get("load_model") == "thesis"
    mass, com = specs.tool["mass"]["mass_kg"], np.asarray(specs.tool["mass"]["com_m"], float)
    arm_gravity = planner.get("include_arm_gravity", True)
    roles, actual, reference, taus, paths = expected_roles(specs), [], [], [], {}
    deepest, deepest_pair, allowed_depth, clearance = 0.0, None, {}, {}
    for name in plan["execution_order"]:
        v = values[name]
        Q, segs, ends = np.asarray(v["joint_path"], float), v["segments"], roles.get(name, {})
        worst_row, samples, seg_detail = 0.0, 0, []
        for si, seg in enumerate(segs):
            says, held, opening = _label_role(seg["label"]), seg["held"], seg["gripper"][
                "opening_m"]
            pos = "action" if v["kind"] == "action" else "first" if si == 0 and "first" in ends \
                else "last" if si == len(segs) - 1 and "last" in ends else "middle"
            role, allowed = ends.get(pos, ("free", set()))
            where = f"{name} segment {si} '{seg['label']}'"
            if says != role or seg["kind"] != {"free": "free", "action": "action"}.get(
                    role, "straight"):
                problems.append(f"{where} ({seg['kind']}): expected a '{role}' segment here")
            if _pairs(seg["allowed_contacts"]) != allowed:
                problems.append(f"{where}: the plan allows {_fmt(_pairs(seg['allowed_contacts']))}"
                                f", the spec {_fmt(allowed)}")
            if held != (v["kind"] != "transit"):
                problems.append(f"{where}: held={held} on a {v['kind']} path")
            if not held and abs(opening - gripper["max_opening_m"]) > 1e-9:
                problems.append(f"{where}: the open gripper is at {opening} m, not max_opening_m")
            if held and (abs(opening - width) > 1e-6 or seg["gripper"]["grasp"] != g_name):
                problems.append(f"{where}: pads {opening} m apart on a {width} m handle")
            frames, violations = [], {}
            for k, (q, e, s) in enumerate(dense(Q, seg["start"], seg["end"])):
                T_ee = world.set_state(q, opening, T_tool_ee if held else None)
                T_tool = world.T_world_tool
                A = T_tool @ T_tool_action
                samples += 1
                frames.append(T_ee if says in ("approach", "retreat") else
                              A if says in ("onto", "off") else T_tool)
                if s == 0.0:  # a configuration of the plan: its tool row
                    row = np.asarray(v["tool_xyz_qxyzw"][e], float)
                    worst_row = max(worst_row, float(np.linalg.norm(row[:3] - T_tool[:3, 3])),
                                    rot_angle(quat_matrix(row[3:]).T @ T_tool[:3, :3]))
                for pair, d in world.distances(tool_moves=held).items():
                    key = "|".join(pair)
                    if frozenset(pair) in always or _allowed(pair, allowed) or (
                            held and frozenset(pair) in on_handle):
                        allowed_depth[key] = min(allowed_depth.get(key, 0.0), d)
                        continue
                    clearance[key] = min(clearance.get(key, QUERY_M), d)
                    if d < -PENETRATION_TOL_M and d < violations.get(pair, (0, 0.0))[1]:
                        violations[pair] = (k, d)
                    if -d > deepest:
                        deepest, deepest_pair = -d, list(pair)
                if v["kind"] == "action":
                    actual.append(A)
                    reference.append(interpolate(waypoints[e], waypoints[min(
                        e + 1, len(waypoints) - 1)], s))
                    R_w = waypoints[0][:3, :3] if in_start else A[:3, :3]  # the wrench's axes
                    weight = (T_tool[:3, :3] @ com + T_tool[:3, 3],
                              np.array([0.0, 0.0, -mass * GRAVITY]), np.zeros(3))
                    task = (A[:3, 3], profile[e] * R_w @ wrench[:3], profile[e] * R_w @ wrench[3:])
                    if thesis:  # the hand holds the whole load: dense samples
                        taus.append(world.static_torques([weight, task], arm_gravity))
            problems += [f"{where} sample {k}: {a} and {b} penetrate by {-d * 1e3:.3f} mm "
                         "(not allowed here)" for (a, b), (k, d) in sorted(violations.items())]
            dev = _line_deviation(frames, *lines[says]) if says in lines else None
            if dev is not None and dev > STRAIGHT_TOL_M:
                problems.append(f"{where}: not the straight '{says}' motion it is labelled "
                                f"(off its line by {dev * 1e3:.2f} mm)")
            seg_detail.append({"label": seg["label"], "samples": len(frames),
                               "line_deviation_m": dev})
        if worst_row > TOOL_ROW_TOL_M:
            problems.append(f"{name}: tool_xyz_qxyzw differs from the referee's FK by "
                            f"{worst_row:.3g} (m or rad)")
        paths[name] = {"samples": samples, "worst_tool_row_error": worst_row,
                       "segments": seg_detail}
        for end, q in ((v.get("from"), Q[0]), (v.get("to"), Q[-1])):
            if end == "grasp":
                dev = pose_distance(world.set_state(q, gripper["max_opening_m"], None), rest_ee)
                paths[name]["grasp_error_m"] = dev
                if dev > GRASP_TOL_M:
                    problems.append(f"{name}: the hand at 'grasp' is {dev * 1e3:.3f} mm (pose "
                                    "metric) from the grasp on the resting tool")
    fr = frechet(actual, reference, pose_distance)
    fr_pos = frechet(actual, reference, lambda a, b: float(np.linalg.norm(a[:3, 3] - b[:3, 3])))
    tol = planner.get("frechet_tolerance_m", 0.01)
    if fr > tol:
        problems.append(f"the action frame's Fréchet distance from the tool path, "
                        f"{fr * 1e3:.2f} mm, exceeds frechet_tolerance_m ({tol * 1e3:g} mm)")
    forces = _check_forces(plan, specs, world, T_tool_ee, waypoints, width, problems)
    if taus:
        peak = (np.abs(np.array(taus)) / world.torque_limits()).max(axis=0)
        if peak.max() > 1:
            problems.append(f"a torque limit is exceeded on the action: |tau|/limit "
                            f"{peak.max():.3f}")
    else:  # statics: the distribution is the plan's, at its configurations
        peak = np.full(1, forces.get("force_peak_torque_ratio", 0.0))
    return {
        "task": plan.get("task"), "samples": sum(x["samples"] for x in paths.values()),
        "deepest_penetration_m": deepest, "deepest_pair": deepest_pair,
        "closest_disallowed": min(([d, k.split("|")] for k, d in clearance.items()),
                                  default=[QUERY_M, None]),
        "worst_frechet_m_at_action_frame": fr, "frechet_position_m_at_action_frame": fr_pos,
        "plan_frechet_m_at_action_frame": next(
            x for x in values.values() if x["kind"] == "action").get("frechet_m_at_action_frame"),
        "peak_torque_ratio": float(peak.max()), "peak_torque_ratio_per_joint": peak.tolist(),
        "plan_peak_torque_ratio": max(plan.get("summary", {}).get("peak_torque_ratio") or [0.0]),
        "arm_gravity": arm_gravity, "tool_surface": world.tool_fidelity, **forces,
        "margins_m": world.margins,
        "robot_margin_spread_m": world.margins["robot"] - min(world.link_margins.values()),
        "detail": {"paths": paths, "deepest_allowed_m": allowed_depth,
                   "closest_disallowed_m": clearance,
                   "link_margins_m": world.link_margins},
    }


FORCE_TOL = 1e-5  # N, N·m: equilibrium residual, cone membership, torques against the plan's


def _roll_contact(tp: dict[str, Any], pose: np.ndarray) -> np.ndarray:
    """Where a roll path's circular profile touches the part with the action frame at
    ``pose`` (start frame): the image of the profile's centre plus its radius along the
    start's radial direction (the part's surface does not move)."""
    a = np.asarray(tp["axis"], float) / np.linalg.norm(tp["axis"])
    c = np.asarray(tp["center"], float)
    radial = np.asarray(tp["contact"], float) - c
    radial -= a * (a @ radial)
    return (pose @ np.r_[c, 1.0])[:3] + radial


def _check_forces(plan: dict[str, Any], specs: Specs, world: RefereeWorld,
                  T_tool_ee: np.ndarray, waypoints: np.ndarray, opening: float,
                  problems: list[str]) -> dict[str, Any]:
    """The plan's force plan at each configuration of its action, in the referee's own
    terms: the tool in equilibrium under its weight, the level's work (with its profile),
    the part's reactions (of the kinds the task allows, each in its set or cone) and the
    hand's wrench; the pads' forces in their cones, summing to the hand's wrench; the joint
    torques of the referee's dynamics for that hand wrench equal to the plan's and within
    the limits. Returns the worst residuals and the peak torque ratio at the waypoints."""
    fp = plan.get("force_plan")
    if fp is None:
        problems.append("the solved plan has no force plan")
        return {}
    task, gripper = specs.task, specs.robot["gripper"]
    level = task["wrench"]["levels"][plan["wrench_level"]]
    wrench = np.asarray(level["wrench"], float)
    in_start = task["wrench"].get("expressed_in", "start") == "start"
    reaction = task["wrench"].get("reaction")
    if reaction in (None, "none") or plan.get("load_model") == "thesis":
        reaction = None
    mass, com = specs.tool["mass"]["mass_kg"], np.asarray(specs.tool["mass"]["com_m"], float)
    mu_pad = specs.tool.get("finger_friction") or gripper["friction_coefficient"]
    N, r = gripper["grip_force_n"], gripper["pad_radius_m"]
    k = 0.6 * r  # docs/architecture.md: torsion per radius of a circular patch
    act = next(v for v in plan["values"].values() if v["kind"] == "action")
    Q = np.asarray(act["joint_path"], float)
    rows = fp["waypoints"]
    if len(rows) != len(Q):
        problems.append(f"the force plan has {len(rows)} waypoints for {len(Q)} configurations")
        return {}
    profile = level.get("profile") or [1.0] * len(Q)
    S = waypoints[0]
    rel = [inv(S) @ w for w in waypoints]
    limits = world.torque_limits()
    worst = {"equilibrium": 0.0, "cone": 0.0, "torque": 0.0}
    peak = np.zeros(len(limits))
    for i, (q, row) in enumerate(zip(Q, rows, strict=True)):
        where = f"force plan waypoint {i}"
        if row["hand_wrench"] is None:
            problems.append(f"{where}: no distribution of the load (the plan relies on none)")
            continue
        T_ee = world.set_state(q, opening, T_tool_ee)
        o, R_ee = T_ee[:3, 3], T_ee[:3, :3]
        A = world.T_world_tool @ specs.action_frame()
        R_w = S[:3, :3] if in_start else A[:3, :3]
        loads = [(world.T_world_tool[:3, :3] @ com + world.T_world_tool[:3, 3],
                  np.array([0.0, 0.0, -mass * GRAVITY]), np.zeros(3)),
                 (A[:3, 3], profile[i] * R_w @ wrench[:3], profile[i] * R_w @ wrench[3:])]
        hw = np.asarray(row["hand_wrench"], float)
        loads.append((o, R_ee @ hw[:3], R_ee @ hw[3:]))
        got = row["reactions"] or {"bilateral": [], "contacts": {}}
        if reaction is None:
            if got["bilateral"] or got["contacts"]:
                problems.append(f"{where}: reactions where the task has none")
        else:
            bil = reaction.get("bilateral") or {}
            axes = [f"f_{a}" for a in bil.get("forces", [])] + \
                [f"m_{a}" for a in bil.get("moments", [])]
            if fp["bilateral_axes"] != axes or len(got["bilateral"]) != len(axes):
                problems.append(f"{where}: bilateral components {fp['bilateral_axes']}, the "
                                f"task allows {axes}")
            else:
                for ax, val in zip(axes, got["bilateral"], strict=True):
                    e = S[:3, :3][:, "xyz".index(ax[2])] * val
                    loads.append((S[:3, 3], e, np.zeros(3)) if ax[0] == "f" else
                                 (S[:3, 3], np.zeros(3), e))
            contacts = {c["name"]: c for c in reaction.get("contacts", [])}
            if set(got["contacts"]) != set(contacts):
                problems.append(f"{where}: contacts {sorted(got['contacts'])}, the task has "
                                f"{sorted(contacts)}")
            for name, f in got["contacts"].items():
                c = contacts.get(name)
                if c is None:
                    continue
                f = np.asarray(f, float)
                n = np.asarray(c["normal"], float) / np.linalg.norm(c["normal"])
                fn = float(f @ n)
                excess = max(-fn, float(np.linalg.norm(f - fn * n)) - c[
                    "friction_coefficient"] * fn)
                worst["cone"] = max(worst["cone"], excess)
                if excess > FORCE_TOL:
                    problems.append(f"{where}: contact {name}'s force {f.round(3).tolist()} N "
                                    f"is outside its friction cone by {excess:.3g} N")
                pt = _roll_contact(task["tool_path"], rel[i]) if c["point"] == "rolling" \
                    else np.asarray(c["point"], float)
                loads.append(((S @ np.r_[pt, 1.0])[:3], S[:3, :3] @ f, np.zeros(3)))
        F = sum(f for _, f, _ in loads)
        M = sum(m + np.cross(x - o, f) for x, f, m in loads)
        res = float(max(np.abs(F).max(), np.abs(M).max()))
        worst["equilibrium"] = max(worst["equilibrium"], res)
        if res > FORCE_TOL * max(1.0, float(np.abs(wrench).max())):
            problems.append(f"{where}: the tool is not in equilibrium: residual {res:.3g} "
                            "(N or N·m)")
        if row["pads"] is not None:
            h = 0.5 * opening
            total = np.zeros(6)
            for side, (nf, tx, tz, mx, my, mz) in zip((1.0, -1.0), row["pads"], strict=True):
                total += [tx, -side * nf, tz, mx + side * h * tz, my, mz - side * h * tx]
                excess = max(-nf, math.hypot(tx, tz, my / k) - mu_pad * nf,
                             math.hypot(mx, mz) - r * nf)
                worst["cone"] = max(worst["cone"], excess)
                if excess > FORCE_TOL:
                    problems.append(f"{where}: a pad is outside its cone by {excess:.3g}")
            squeeze = row["pads"][0][0] + row["pads"][1][0] - 2.0 * N
            if abs(squeeze) > FORCE_TOL or np.abs(total - hw).max() > FORCE_TOL:
                problems.append(f"{where}: the pads do not give the hand's wrench (squeeze "
                                f"off by {squeeze:.3g} N)")
        tau = world.static_torques([(o, -R_ee @ hw[:3], -R_ee @ hw[3:])],
                                   planner_arm_gravity(specs))
        err = float(np.abs(tau - np.asarray(row["joint_torques"], float)).max())
        worst["torque"] = max(worst["torque"], err)
        if err > 1e-4:
            problems.append(f"{where}: joint torques differ from the referee's by {err:.3g} N·m")
        peak = np.maximum(peak, np.abs(tau) / limits)
    if peak.max() > 1.0 + 1e-9:
        problems.append(f"the force plan exceeds a torque limit: |tau|/limit {peak.max():.3f}")
    return {"force_residuals": worst, "force_peak_torque_ratio": float(peak.max()),
            "least_critical_scale": {key: min(w["critical_scale"][key] for w in rows)
                                     for key in ("C0", "C2", "joint")}}


def planner_arm_gravity(specs: Specs) -> bool:
    """Whether the torques hold the arm's own weight too (the task's include_arm_gravity)."""
    return bool(specs.planner.get("include_arm_gravity", True))


def _machine() -> dict[str, Any]:
    """The referee's own provenance: the commit of the checkout it runs in, the machine."""
    import platform
    import subprocess

    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=Path(__file__).parent,
                                capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        commit = None
    return {"commit": commit, "platform": platform.platform(), "python":
            platform.python_version(), "pybullet_api": p.getAPIVersion()}


def main(argv: list[str]) -> int:
    """``python -m tests.referee [--out FILE] plan.json ...``: print one JSON object (each
    plan's report without its detail, the worst figures over all plans, the referee's
    provenance), and with ``--out`` write it to FILE too; exit 0 when every plan is ok."""
    out = None
    if len(argv) >= 2 and argv[0] == "--out":
        out, argv = Path(argv[1]), argv[2:]
    reports = {a: referee(Path(a)) for a in argv}
    for r in reports.values():
        r.pop("detail", None)
    deepest = max(reports, key=lambda k: reports[k].get("deepest_penetration_m", 0.0))
    worst = max(reports, key=lambda k: reports[k].get("worst_frechet_m_at_action_frame", 0.0))
    ok = all(r["ok"] for r in reports.values())
    text = json.dumps({
        "ok": ok, "plans": reports,
        "deepest_penetration_m": reports[deepest].get("deepest_penetration_m"),
        "deepest_penetration_plan": deepest, "deepest_pair": reports[deepest].get("deepest_pair"),
        "worst_frechet_m_at_action_frame": reports[worst].get("worst_frechet_m_at_action_frame"),
        "worst_frechet_plan": worst, "referee": _machine()}, indent=1)
    print(text)
    if out is not None:
        out.write_text(text + "\n")
    return 0 if ok else 1


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit("usage: python -m tests.referee [--out FILE] plan.json [plan.json ...]")
    sys.exit(main(sys.argv[1:]))
