"""The results the docs quote are generated (tests/doc_blocks.py), never typed: every block in
README.md, docs/architecture.md and results/README.md is what the committed stores and the
code give now, and no block is left without a generator or a generator without a block."""

from __future__ import annotations

import pytest

from tests import doc_blocks


def _blocks() -> list[tuple[str, str, str]]:
    return [(f.name, name, body) for f in doc_blocks.FILES if f.exists()
            for name, body in doc_blocks.blocks_in(f.read_text(encoding="utf-8"))]


@pytest.mark.parametrize(("file", "name", "body"), _blocks(),
                         ids=[f"{f}:{n}" for f, n, _ in _blocks()])
def test_a_generated_block_is_what_the_store_and_the_code_give_now(
        file: str, name: str, body: str) -> None:
    assert name in doc_blocks.BLOCKS, f"{file}: no generator for block {name!r}"
    fresh = doc_blocks.BLOCKS[name]()
    assert body == fresh, (
        f"{file}: block {name!r} is stale; run `python -m tests.doc_blocks`")


def test_every_generator_has_its_block_and_the_time_mask_hides_only_durations() -> None:
    used = {name for _, name, _ in _blocks()}
    assert used == set(doc_blocks.BLOCKS)
    assert doc_blocks.masked("wrote 56 files to x in 2.0 s; 3 trials in 42 s") == (
        "wrote 56 files to x in … s; 3 trials in … s")
    assert doc_blocks.masked("| 0.41 s [0.30, 0.52] |") == "| 0.41 s [0.30, 0.52] |"


def test_the_readmes_words_on_the_stored_torque_checks_hold() -> None:
    """README, "Execution in dynamics": the plans made with the torque check do not fault in
    either simulator with the URDF's inertias (the ones the check plans with), and their
    peaks stay within MODEL_RESERVE of the check's bound, in the committed store."""
    from tooluse.model.timing import MODEL_RESERVE

    _, agg = doc_blocks._part("validate")
    rows = [e for e in agg.engines if e.variant == "torque_on"]
    assert rows and all(e.plans > 0 for e in rows)
    for e in rows:
        for k in ("pybullet/urdf", "mujoco/urdf"):
            assert e.faults[k].k == 0, (e.task, k)
            assert e.over_check[k][1] <= MODEL_RESERVE, (e.task, k)
