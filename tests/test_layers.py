"""The layers of docs/architecture.md hold in the code: import-linter's contracts in
pyproject.toml (layers, and no import cycle among the modules of any package)."""

from __future__ import annotations

import re

import pytest
from importlinter.cli import lint_imports

from .conftest import ROOT


def test_the_import_contracts_are_kept(capsys: pytest.CaptureFixture[str]) -> None:
    code = lint_imports(config_filename=str(ROOT / "pyproject.toml"), no_cache=True,
                        no_logo=True)
    out = capsys.readouterr().out
    assert code == 0 and "2 kept, 0 broken" in out, out


def test_the_architecture_doc_lists_the_layers_of_the_contract() -> None:
    """docs/architecture.md's layer table names the contract's layers, bottom up."""
    config = (ROOT / "pyproject.toml").read_text()
    block = config[config.index('type = "layers"'):]
    layers = re.findall(r'"(tooluse[^"]*)"', block[: block.index("]")])
    contract = [name for layer in reversed(layers) for name in layer.split(" | ")]
    doc = (ROOT / "docs" / "architecture.md").read_text()
    table = doc[doc.index("## Layers"):]
    rows = [m for m in re.findall(r"^\| [^|]+ \| `(tooluse/[a-z_]+)(?:/|\.py)`", table, re.M)]
    assert [r.replace("/", ".") for r in rows] == contract
