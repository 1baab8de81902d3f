"""The command line: version, help with examples, schema output, tools build and --check."""

from __future__ import annotations

import json
from pathlib import Path

import trimesh
from typer.testing import CliRunner

from tooluse import __version__
from tooluse.cli import app
from tooluse.tools.build import PART_NAMES

runner = CliRunner()


def test_version_and_every_command_has_help_with_an_example() -> None:
    result = runner.invoke(app, ["--version"])
    assert result.exit_code == 0 and result.stdout.strip() == f"tooluse {__version__}"
    for command in (["validate"], ["schema"], ["tools"], ["tools", "build"]):
        help_text = runner.invoke(app, [*command, "--help"]).stdout
        assert "Example: tooluse" in help_text, command


def test_schema_writes_json_schema_and_markdown(tmp_path: Path) -> None:
    result = runner.invoke(app, ["schema"])
    assert result.exit_code == 0
    schema = json.loads(result.stdout)
    assert schema["discriminator"]["propertyName"] == "kind"
    out = tmp_path / "ref.md"
    assert runner.invoke(app, ["schema", "--markdown", "--out", str(out)]).exit_code == 0
    assert out.read_text().startswith("# Spec language reference")


def test_tools_build_writes_printable_stls_and_check_detects_a_changed_file(
    tmp_path: Path,
) -> None:
    result = runner.invoke(app, ["tools", "build", "--out", str(tmp_path), "--json"])
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    assert sorted(Path(p).stem for p in report["files"]) == sorted(PART_NAMES)
    for name in PART_NAMES:
        mesh = trimesh.load_mesh(tmp_path / f"{name}.stl")
        assert mesh.is_watertight and mesh.volume > 0
    assert runner.invoke(app, ["tools", "build", "--check", "--out", str(tmp_path)]).exit_code == 0
    (tmp_path / "nut.stl").write_bytes(b"solid broken\nendsolid broken\n")
    check = runner.invoke(app, ["tools", "build", "--check", "--out", str(tmp_path), "--json"])
    assert check.exit_code == 1
    assert json.loads(check.stdout) == {"out": str(tmp_path), "up_to_date": False,
                                        "differ": ["nut"]}
    assert not list(tmp_path.glob("*.tmp"))


def test_committed_stl_files_are_what_the_installed_build_makes() -> None:
    """tools_stl/ (what the specs, the hashes in plan.json and the referee read) is reproducible
    from the code with the pinned dependencies (manifold3d 4.0 triangulated differently)."""
    repo_stl = Path(__file__).resolve().parents[1] / "tools_stl"
    check = runner.invoke(app, ["tools", "build", "--check", "--out", str(repo_stl), "--json"])
    assert check.exit_code == 0, check.output
    assert json.loads(check.stdout)["up_to_date"] is True
