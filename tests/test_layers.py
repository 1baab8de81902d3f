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


def test_a_module_over_400_lines_says_why_at_its_top() -> None:
    """Small modules of one concept: a module of tooluse/ longer than 400 lines gives its
    reason in its docstring ("Why one module over 400 lines: ...")."""
    import ast

    long = []
    for path in sorted((ROOT / "tooluse").rglob("*.py")):
        text = path.read_text(encoding="utf-8")
        if text.count("\n") > 400:
            doc = ast.get_docstring(ast.parse(text)) or ""
            if "Why one module over 400 lines:" not in doc:
                long.append(str(path.relative_to(ROOT)))
    assert not long, f"over 400 lines without a reason at the top: {long}"
