"""Tests of the printable tool / holder / rig meshes in ``tools_stl/`` (all lengths in mm)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh

from tooluse.geometry.mass import mass_properties
from tooluse.tools import build, checks, models

ROOT = Path(__file__).resolve().parents[1]
STL_DIR = ROOT / "tools_stl"

HANDLE_LO = np.array([-15.0, -10.0, -60.0])
HANDLE_HI = np.array([15.0, 10.0, 60.0])
FINGER = 8.0
HANDLE_VOLUME = float(np.prod(HANDLE_HI - HANDLE_LO))
EMPTY = 1e-6  # mm³: "no intersection"


def _box(lo: np.ndarray, hi: np.ndarray) -> trimesh.Trimesh:
    return trimesh.creation.box(bounds=np.array([lo, hi], dtype=float))


def _volume(mesh: trimesh.Trimesh) -> float:
    if len(mesh.faces) == 0:
        return 0.0
    with np.errstate(invalid="ignore", divide="ignore"):  # zero-volume (touching) results
        return float(mesh.volume)


def _intersection_volume(a: trimesh.Trimesh, b: trimesh.Trimesh) -> float:
    return _volume(trimesh.boolean.intersection([a, b], engine="manifold"))


def _placed(mesh: trimesh.Trimesh, T: np.ndarray) -> trimesh.Trimesh:
    out = mesh.copy()
    out.apply_transform(np.asarray(T, dtype=float))
    return out


@pytest.fixture(scope="module")
def stl() -> dict[str, trimesh.Trimesh]:
    """The committed STL files, keyed by stem."""
    return {
        name: trimesh.load_mesh(STL_DIR / f"{name}.stl", file_type="stl")
        for name in build.PART_NAMES
    }


# ------------------------------------------------------------------------------------------
# Files, printability, determinism
# ------------------------------------------------------------------------------------------


def test_part_names_match_committed_files() -> None:
    assert len(set(build.PART_NAMES)) == len(build.PART_NAMES)
    assert {p.stem for p in STL_DIR.glob("*.stl")} == set(build.PART_NAMES)
    assert set(build.features()) == set(build.PART_NAMES)


@pytest.mark.parametrize("name", build.PART_NAMES)
def test_committed_stl_is_printable(stl: dict[str, trimesh.Trimesh], name: str) -> None:
    mesh = stl[name]
    assert mesh.is_watertight
    assert mesh.is_winding_consistent
    assert mesh.is_volume
    assert mesh.volume > 0.0
    bed = np.sort([220.0, 220.0, 250.0])
    assert np.all(np.sort(mesh.extents) <= bed + 1e-9)
    assert checks.check_printable(mesh) == []
    assert len(mesh.faces) < 2000  # simple geometry, small files


def test_fresh_build_matches_committed(tmp_path: Path, stl: dict[str, trimesh.Trimesh]) -> None:
    paths = build.build_all(tmp_path)
    assert sorted(p.stem for p in paths) == sorted(build.PART_NAMES)
    for path in paths:
        fresh = trimesh.load_mesh(path, file_type="stl")
        ref = stl[path.stem]
        assert len(fresh.vertices) == len(ref.vertices), path.stem
        assert fresh.volume == pytest.approx(ref.volume, rel=1e-6), path.stem
        np.testing.assert_allclose(fresh.bounds, ref.bounds, atol=1e-6, rtol=0.0)


def test_build_is_deterministic_in_memory() -> None:
    a, b = build.build_meshes(), build.build_meshes()
    for name in build.PART_NAMES:
        assert np.array_equal(a[name].vertices, b[name].vertices), name
        assert np.array_equal(a[name].faces, b[name].faces), name


# ------------------------------------------------------------------------------------------
# Tool frame contract: the common handle and the finger clearance
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("tool", build.TOOL_NAMES)
def test_tools_share_exactly_the_handle(stl: dict[str, trimesh.Trimesh], tool: str) -> None:
    mesh = stl[tool]
    handle = _box(HANDLE_LO, HANDLE_HI)
    assert _intersection_volume(mesh, handle) == pytest.approx(HANDLE_VOLUME, rel=1e-6)
    grow = np.array([FINGER, FINGER, 0.0])  # around the four long faces, over z ∈ [-60, 60]
    clearance = _box(HANDLE_LO - grow, HANDLE_HI + grow)
    in_region = trimesh.boolean.intersection([mesh, clearance], engine="manifold")
    extra = trimesh.boolean.difference([in_region, handle], engine="manifold")
    assert _volume(extra) < EMPTY
    # nothing of the tool behind the handle end either
    assert mesh.bounds[0][2] == pytest.approx(-60.0, abs=1e-6)
    assert mesh.bounds[0][0] <= -15.0 + 1e-6 and mesh.bounds[1][0] >= 15.0 - 1e-6


# ------------------------------------------------------------------------------------------
# Holders
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("tool", build.TOOL_NAMES)
def test_holder_fits_tool(stl: dict[str, trimesh.Trimesh], tool: str) -> None:
    holder = stl[f"holder_{tool}"]
    T = np.array(build.features()[f"holder_{tool}"]["T_holder_tool"], dtype=float)
    assert build.features()[f"holder_{tool}"]["tool"] == tool
    np.testing.assert_allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-12)
    assert np.linalg.det(T[:3, :3]) == pytest.approx(1.0)
    assert T[2, 2] == pytest.approx(-1.0)  # tool +z (working end) points down

    # flat bottom on z = 0, origin at the centre of the bottom face
    assert holder.bounds[0][2] == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_allclose(holder.bounds[:, :2].mean(axis=0), 0.0, atol=1e-9)
    bottom = holder.faces[np.all(np.abs(holder.vertices[holder.faces][:, :, 2]) < 1e-9, axis=1)]
    assert len(bottom) > 0

    placed = _placed(stl[tool], T)
    assert _intersection_volume(holder, placed) < EMPTY

    # the holder keeps >= 8 mm from the handle (the handle box dilated by 8 mm is empty)
    dilated = _placed(_box(HANDLE_LO - FINGER, HANDLE_HI + FINGER), T)
    assert _intersection_volume(holder, dilated) < EMPTY
    handle = _placed(_box(HANDLE_LO, HANDLE_HI), T)
    assert handle.bounds[0][2] >= holder.bounds[1][2] + FINGER  # handle stands above the top

    # the pocket clearance is exact on axis-aligned faces, up to ~1.4x on slanted ones:
    # moving the tool 1.5 clearances down hits the pocket floor
    move = 1.5 * models.HolderDims().clearance
    down = np.eye(4)
    down[2, 3] = -move
    assert _intersection_volume(holder, _placed(placed, down)) > 1e-3
    # ... and 1.5 clearances sideways (±x, ±y) hits a pocket wall
    for axis in (0, 1):
        for sign in (-1.0, 1.0):
            shift = np.eye(4)
            shift[axis, 3] = move * sign
            assert _intersection_volume(holder, _placed(placed, shift)) > 1e-3, (axis, sign)


# ------------------------------------------------------------------------------------------
# Features
# ------------------------------------------------------------------------------------------
#
# Every key in FEATURES is classified here (the test fails on unclassified keys):
#   "surface": a point on the part; checked to lie within 2 mm of the mesh surface.
#   "cavity":  a point inside a slot / jaw / hole / bore; checked NOT to be inside the solid
#              (winding number), with probe offsets that must be outside resp. inside solid.
#   "sheet":   a point on the top of the (separate) sheet, placed at T_block_sheet; checked
#              within 2 mm of the placed sheet's surface.
#   "dir":     a unit vector.     "pose": a 4×4 rigid transform.
#   "scalar":  a positive number. "size": a positive 3-vector.  "name": a string.

SURFACE, CAVITY, SHEET, DIR, POSE, SCALAR, SIZE, NAME = (
    "surface",
    "cavity",
    "sheet",
    "dir",
    "pose",
    "scalar",
    "size",
    "name",
)

FEATURE_KINDS: dict[tuple[str, str], str] = {
    ("hammer", "claw"): CAVITY,
    ("hammer", "claw_nail_axis"): DIR,
    ("hammer", "claw_slot_dir"): DIR,
    ("hammer", "claw_tip"): SURFACE,  # in the slot gap at the tip: 1.5 mm from the slot walls
    ("hammer", "pivot"): SURFACE,
    ("hammer", "pivot_normal"): DIR,
    ("hammer", "striking_face"): SURFACE,
    ("hammer", "striking_normal"): DIR,
    ("screwdriver", "tip"): SURFACE,
    ("screwdriver", "tip_axis"): DIR,
    ("screwdriver", "blade_dir"): DIR,
    ("screwdriver", "blade_width"): SCALAR,
    ("screwdriver", "tip_thickness"): SCALAR,
    ("wrench", "jaw_center"): CAVITY,
    ("wrench", "nut_axis"): DIR,
    ("wrench", "jaw_open_dir"): DIR,
    ("wrench", "jaw_width"): SCALAR,
    ("wrench", "T_wrench_nut"): POSE,
    ("knife", "edge_start"): SURFACE,
    ("knife", "edge_end"): SURFACE,
    ("knife", "edge_mid"): SURFACE,
    ("knife", "edge_normal"): DIR,
    ("knife", "blade_normal"): DIR,
    ("nail_block", "hole_top"): CAVITY,
    ("nail_block", "hole_axis"): DIR,
    ("nail_block", "hole_diameter"): SCALAR,
    ("nail_block", "hole_depth"): SCALAR,
    ("screw_block", "hole_top"): CAVITY,
    ("screw_block", "hole_axis"): DIR,
    ("screw_block", "hole_diameter"): SCALAR,
    ("screw_block", "hole_depth"): SCALAR,
    ("bolt_base", "bolt_top"): SURFACE,
    ("bolt_base", "bolt_axis"): DIR,
    ("bolt_base", "bolt_diameter"): SCALAR,
    ("bolt_base", "T_base_nut_seated"): POSE,
    ("nut", "center"): CAVITY,
    ("nut", "axis"): DIR,
    ("nut", "across_flats"): SCALAR,
    ("nut", "thickness"): SCALAR,
    ("nut", "bore_diameter"): SCALAR,
    ("cutting_block", "cut_start"): SHEET,
    ("cutting_block", "cut_end"): SHEET,
    ("cutting_block", "cut_mid"): SHEET,
    ("cutting_block", "cut_dir"): DIR,
    ("cutting_block", "cut_normal"): DIR,
    ("cutting_block", "T_block_sheet"): POSE,
    ("cutting_block", "sheet_size"): SIZE,
    ("sheet", "size"): SIZE,
    **{(f"holder_{t}", "T_holder_tool"): POSE for t in build.TOOL_NAMES},
    **{(f"holder_{t}", "T_holder_tool_rest"): POSE for t in build.TOOL_NAMES},
    **{(f"holder_{t}", "tool"): NAME for t in build.TOOL_NAMES},
}

# Probe offsets (mm) for cavity features: (must be outside the solid, must be inside the solid).
CAVITY_PROBES: dict[tuple[str, str], tuple[list[tuple[float, float, float]], list]] = {
    # nail in the 3 mm claw slot, flanked by the two prongs at y = ±2.5
    ("hammer", "claw"): ([(0, 0, 0)], [(0, 2.5, 0), (0, -2.5, 0)]),
    # nut centre between the jaw flats at x = ±6.6
    ("wrench", "jaw_center"): ([(0, 0, 0), (0, 0, 6)], [(7.1, 0, 0), (-7.1, 0, 0)]),
    # Ø1.5 pilot hole: hollow down the axis, solid 1.25 mm off it
    ("nail_block", "hole_top"): (
        [(0, 0, 0), (0, 0, -10), (0, 0, -19.5)],
        [(1.25, 0, -10), (-1.25, 0, -10), (0, 1.25, -10), (0, -1.25, -10), (0, 0, -20.5)],
    ),
    # Ø3 screw hole
    ("screw_block", "hole_top"): (
        [(0, 0, 0), (0, 0, -12), (0, 0, -24.5)],
        [(2.0, 0, -12), (-2.0, 0, -12), (0, 2.0, -12), (0, -2.0, -12), (0, 0, -25.5)],
    ),
    # Ø8.4 bore of the 13 mm nut
    ("nut", "center"): ([(0, 0, 0), (3.9, 0, 0)], [(5.3, 0, 0), (-5.3, 0, 0), (0, 5.3, 0)]),
}

# Outward normals of surface features: p + 0.3 n is outside the solid, p - 0.3 n inside.
SURFACE_NORMALS: dict[tuple[str, str], str] = {
    ("hammer", "striking_face"): "striking_normal",
    ("hammer", "pivot"): "pivot_normal",
    ("screwdriver", "tip"): "tip_axis",
    ("knife", "edge_mid"): "edge_normal",
    ("bolt_base", "bolt_top"): "bolt_axis",
}


def test_every_feature_is_classified() -> None:
    keys = {(part, k) for part, feats in build.features().items() for k in feats}
    assert keys == set(FEATURE_KINDS)
    assert set(CAVITY_PROBES) == {k for k, v in FEATURE_KINDS.items() if v == CAVITY}


@pytest.mark.parametrize("key", sorted(FEATURE_KINDS), ids=lambda k: f"{k[0]}.{k[1]}")
def test_feature(stl: dict[str, trimesh.Trimesh], key: tuple[str, str]) -> None:
    part, name = key
    kind = FEATURE_KINDS[key]
    value = build.features()[part][name]
    mesh = stl[part]
    if kind == SURFACE:
        p = np.asarray(value, dtype=float)
        assert checks.surface_distance(mesh, p)[0] <= 2.0
        if key in SURFACE_NORMALS:
            n = np.asarray(build.features()[part][SURFACE_NORMALS[key]], dtype=float)
            assert not checks.contains(mesh, p + 0.3 * n)[0]
            assert checks.contains(mesh, p - 0.3 * n)[0]
    elif kind == CAVITY:
        p = np.asarray(value, dtype=float)
        outside, inside = CAVITY_PROBES[key]
        assert not np.any(checks.contains(mesh, p + np.asarray(outside, dtype=float)))
        assert np.all(checks.contains(mesh, p + np.asarray(inside, dtype=float)))
    elif kind == SHEET:
        T = np.array(build.features()["cutting_block"]["T_block_sheet"], dtype=float)
        sheet = _placed(stl["sheet"], T)
        assert checks.surface_distance(sheet, np.asarray(value, dtype=float))[0] <= 2.0
    elif kind == DIR:
        assert np.linalg.norm(np.asarray(value, dtype=float)) == pytest.approx(1.0, abs=1e-9)
    elif kind == POSE:
        T = np.asarray(value, dtype=float)
        assert T.shape == (4, 4)
        np.testing.assert_allclose(T[3], [0.0, 0.0, 0.0, 1.0])
        np.testing.assert_allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-9)
        assert np.linalg.det(T[:3, :3]) == pytest.approx(1.0)
    elif kind == SCALAR:
        assert isinstance(value, float) and value > 0.0
    elif kind == SIZE:
        assert len(value) == 3 and all(v > 0.0 for v in value)
    else:
        assert value in build.TOOL_NAMES


def test_claw_slot_is_three_mm_and_claw_back_is_a_rolling_circle(
    stl: dict[str, trimesh.Trimesh],
) -> None:
    hammer = stl["hammer"]
    claw = np.asarray(build.features()["hammer"]["claw"], dtype=float)
    # slot walls at y = ±1.5: just inside the slot is empty, just beyond is solid
    assert not np.any(checks.contains(hammer, claw + np.array([[0, 1.4, 0], [0, -1.4, 0]])))
    assert np.all(checks.contains(hammer, claw + np.array([[0, 1.6, 0], [0, -1.6, 0]])))
    # the claw back is a circular arc about the claw centre (the hammer rolls on it when prying)
    d = models.HammerDims()
    phis = np.linspace(5.0, d.claw_sweep_deg - 5.0, 12)
    back = np.array([[*d.claw_point(float(f), d.claw_outer_radius)] for f in phis])
    back3 = np.column_stack([back[:, 0], np.full(len(back), 5.0), back[:, 1]])  # off the slot
    assert np.all(checks.surface_distance(hammer, back3) < 0.2)  # 48-gon facets: sagitta
    assert checks.surface_distance(hammer, claw)[0] == pytest.approx(1.5, abs=1e-6)


def test_nut_fits_wrench_jaw_and_bolt(stl: dict[str, trimesh.Trimesh]) -> None:
    nut = stl["nut"]
    # nut engaged in the wrench jaw
    T_wn = np.array(build.features()["wrench"]["T_wrench_nut"], dtype=float)
    assert _intersection_volume(stl["wrench"], _placed(nut, T_wn)) < EMPTY
    np.testing.assert_allclose(T_wn[:3, 2], build.features()["wrench"]["nut_axis"])
    np.testing.assert_allclose(T_wn[:3, 3], build.features()["wrench"]["jaw_center"])
    # the jaw grips the nut: rotating the engaged nut by 10° about its axis collides
    rot = trimesh.transformations.rotation_matrix(np.deg2rad(10.0), [0, 0, 1])
    assert _intersection_volume(stl["wrench"], _placed(nut, T_wn @ rot)) > 1.0
    # nut threaded down onto the (M8) bolt
    T_bn = np.array(build.features()["bolt_base"]["T_base_nut_seated"], dtype=float)
    assert _intersection_volume(stl["bolt_base"], _placed(nut, T_bn)) < EMPTY
    assert build.features()["nut"]["bore_diameter"] > build.features()["bolt_base"]["bolt_diameter"]
    assert build.features()["wrench"]["jaw_width"] > build.features()["nut"]["across_flats"]


def test_sheet_is_clamped_by_cutting_block(stl: dict[str, trimesh.Trimesh]) -> None:
    T = np.array(build.features()["cutting_block"]["T_block_sheet"], dtype=float)
    sheet = _placed(stl["sheet"], T)
    tray = stl["cutting_block"]
    assert _intersection_volume(tray, sheet) < EMPTY
    # resting on the base: 0.1 mm lower collides; the walls sit <= 0.5 mm from its sides
    down = np.eye(4)
    down[2, 3] = -0.1
    assert _intersection_volume(tray, _placed(sheet, down)) > 1e-3
    for sign in (-1.0, 1.0):
        side = np.eye(4)
        side[1, 3] = 0.5 * sign
        assert _intersection_volume(tray, _placed(sheet, side)) > 1e-3
    # the cut line runs across the sheet's top, above the walls
    start = np.asarray(build.features()["cutting_block"]["cut_start"], dtype=float)
    end = np.asarray(build.features()["cutting_block"]["cut_end"], dtype=float)
    assert start[2] == pytest.approx(sheet.bounds[1][2]) and end[2] == start[2]
    assert tray.bounds[1][2] < start[2]


# ------------------------------------------------------------------------------------------
# Mass properties and checks
# ------------------------------------------------------------------------------------------


def test_mass_properties_of_a_cube() -> None:
    a_mm = 10.0
    cube = trimesh.creation.box(extents=(a_mm, a_mm, a_mm))
    cube.apply_translation((5.0, 7.0, 9.0))
    mp = mass_properties(cube, density_kg_m3=1000.0)
    assert mp.mass_kg == pytest.approx(1e-3, rel=1e-9)
    assert mp.volume_m3 == pytest.approx(1e-6, rel=1e-9)
    np.testing.assert_allclose(mp.com_m, [5e-3, 7e-3, 9e-3], rtol=0, atol=1e-12)
    a = a_mm * 1e-3
    expected = mp.mass_kg * (a**2 + a**2) / 12.0
    np.testing.assert_allclose(mp.inertia_kg_m2, np.eye(3) * expected, rtol=0, atol=1e-15)
    half = mass_properties(cube, density_kg_m3=1000.0, infill=0.5)
    assert half.mass_kg == pytest.approx(0.5e-3)
    assert half.volume_m3 == pytest.approx(1e-6)
    with pytest.raises(ValueError):
        mass_properties(cube, density_kg_m3=1000.0, infill=0.0)


@pytest.mark.parametrize("tool", build.TOOL_NAMES)
def test_tool_mass_properties_are_plausible(stl: dict[str, trimesh.Trimesh], tool: str) -> None:
    mp = mass_properties(stl[tool], density_kg_m3=1240.0)
    assert 0.05 < mp.mass_kg < 0.5
    assert np.all(np.linalg.eigvalsh(mp.inertia_kg_m2) > 0.0)
    assert np.abs(mp.com_m).max() < 0.1


def test_check_printable_reports_problems() -> None:
    assert checks.check_printable(trimesh.creation.box(extents=(240.0, 200.0, 10.0))) == []
    too_big = checks.check_printable(trimesh.creation.box(extents=(230.0, 230.0, 10.0)))
    assert len(too_big) == 1 and "bed" in too_big[0]
    open_box = trimesh.creation.box(extents=(10.0, 10.0, 10.0))
    open_box = trimesh.Trimesh(open_box.vertices, open_box.faces[1:], process=False)
    assert any("watertight" in p for p in checks.check_printable(open_box))
    inverted = trimesh.creation.box(extents=(10.0, 10.0, 10.0))
    inverted.invert()
    assert checks.check_printable(inverted) != []
    assert checks.check_printable(trimesh.Trimesh()) == ["mesh is empty"]
