"""tooluse.report: the hand-made store of tests/fixtures_store.py (its docstring gives every
number) -> aggregates, tables in Markdown/CSV/LaTeX, figures, the HTML page, a comparison;
and the page rendered by headless Chromium."""

from __future__ import annotations

import csv
import html
import io
import json
import re
import shutil
import subprocess
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from tooluse.bench.store import Store
from tooluse.errors import ToolUseError
from tooluse.report.analysis import Analysis, analyse
from tooluse.report.build import build_report
from tooluse.report.compare import FLAG, compare
from tooluse.report.fmt import fmt_rate, fmt_spread
from tooluse.report.rows import Rate, Spread
from tooluse.report.stats import median_iqr, newcombe_difference, wilson
from tooluse.report.table import Table
from tooluse.report.thesis import TABLE_6_1, TABLE_6_3, TABLE_6_6
from tooluse.report.trials import provenance, provenance_table, status_table

from .fixtures_store import fixture_records, write_fixture_store

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def store(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_fixture_store(tmp_path_factory.mktemp("store") / "results")


@pytest.fixture(scope="module")
def built(store: Path) -> dict[str, Any]:
    return build_report(store)


@pytest.fixture(scope="module")
def agg(store: Path) -> Analysis:
    s = Store(store)
    return analyse(s.records(), s.runs())


def _part(a: Analysis, experiment: str) -> Any:
    found = a.part(experiment)
    assert found is not None, experiment
    return found[1]


@pytest.fixture(scope="module")
def tables(agg: Analysis) -> dict[str, Table]:
    out = [status_table(agg.status), *(t for v, a in agg.parts for t in v.tables(a)),
           provenance_table(provenance(agg.records, agg.runs))]
    return {t.key: t for t in out}


def _row(t: Table, *first: str) -> list[str]:
    return next(r for r in t.rows if r[: len(first)] == list(first))


def _cell(t: Table, column: str, *first: str) -> str:
    return _row(t, *first)[t.columns.index(column)]


# ----------------------------------------------------------------------------- stats


def test_wilson_against_a_worked_example() -> None:
    # k = 8, n = 10, z = 1.959964: p = 0.8, z² = 3.841459, z²/n = 0.3841459
    # centre = (p + z²/2n) / (1 + z²/n) = (0.8 + 0.1920729) / 1.3841459 = 0.716740
    # half = z / (1 + z²/n) · sqrt(p(1-p)/n + z²/4n²)
    #      = 1.416010 · sqrt(0.016 + 0.0096036) = 1.416010 · 0.160011 = 0.226578
    # -> [0.490162, 0.943318]
    lo, hi = wilson(8, 10)
    assert lo == pytest.approx(0.490162, abs=2e-6) and hi == pytest.approx(0.943318, abs=2e-6)
    assert (round(lo, 3), round(hi, 3)) == (0.490, 0.943)
    assert wilson(0, 0) == (0.0, 1.0)
    lo0, hi0 = wilson(0, 10)
    assert lo0 == 0.0 and hi0 == pytest.approx(0.277533, abs=2e-6)  # z²/(n + z²)
    assert wilson(10, 10)[1] == 1.0
    with pytest.raises(ValueError):
        wilson(3, 2)


def test_median_iqr_is_numpys_linear_percentiles() -> None:
    # [1, 2, 3, 6, 7]: the quartiles fall on positions 1 and 3 -> 2 and 6
    assert median_iqr([7, 1, 6, 2, 3]) == (3.0, 2.0, 6.0)
    # [0.5, 1, 2, 2.5, 3, 3.5]: q1 at position 1.25 -> 1 + 0.25 · 1; q3 at 3.75 -> 2.5 + 0.375
    assert median_iqr([0.5, 1.0, 2.0, 2.5, 3.0, 3.5]) == pytest.approx((2.25, 1.25, 2.875))
    with pytest.raises(ValueError):
        median_iqr([])


def test_newcombe_difference_is_zero_centred_for_equal_rates() -> None:
    d, lo, hi = newcombe_difference(8, 10, 8, 10)
    assert d == 0.0 and lo == pytest.approx(-hi) and 0.3 < hi < 0.4


# ----------------------------------------------------------------------------- thesis


def test_the_thesis_numbers_are_copied_exactly() -> None:
    assert TABLE_6_1.counts["wrench_turning"] == dict(C0=288, C1=397, C2=349, C3=389, Kin=332,
                                                      Force=190, All=186)
    assert TABLE_6_1.counts["hammer_pulling"]["C3"] == 360
    assert TABLE_6_3.levels["hard"] == (6.23, 6.78, 6.45, 6.68, 6.57, 6.76)
    assert TABLE_6_6.seconds["screw_driving"]["C0"]["failure"] is None  # printed "-"
    assert TABLE_6_6.seconds["knife_cutting"]["C1C2"]["failure"] == 13.94
    # the thesis's own consistency: Force = C0 ∩ C2 <= both, All <= Kin and Force
    for c in TABLE_6_1.counts.values():
        assert c["Force"] <= min(c["C0"], c["C2"]) and c["All"] <= min(c["Kin"], c["Force"])


# ----------------------------------------------------------------------------- aggregates


def test_table_6_1_counts_by_hand(agg: Analysis) -> None:
    rows = {r.task: r for r in _part(agg, "grasps").at("statics")}
    sd = rows["screw_driving"]
    assert sd.counts == dict(C0=7, C1=6, C2=6, C3=6, Kin=5, Force=5, All=3, **{"C0:one_pad": 3})
    t = sd.tally
    assert (sd.n, sd.measured, t.ok, t.failed, t.errors, t.timeouts) == (10, 8, 8, 0, 1, 1)
    assert (sd.expected, sd.missing) == (11, 1)
    hp = rows["hammer_pulling"]
    assert hp.counts == dict(C0=2, C1=2, C2=1, C3=2, Kin=2, Force=1, All=1, **{"C0:one_pad": 2})
    assert (hp.measured, hp.tally.failed) == (3, 1)  # the failed trial has its result: measured


def test_the_other_aggregates_by_hand(agg: Analysis) -> None:
    (layers,) = _part(agg, "layers")
    assert layers.measured == 3 and layers.tally.errors == 1
    assert layers.levels == ["none", "easy", "hard"]
    assert [m.mean for m in layers.passing["hard"]] == [5.0, 2.0, 1.0]
    assert [m.std for m in layers.passing["hard"]] == [1.0, 0.0, 1.0]
    grasps = _part(agg, "grasps")
    (times, _) = grasps.table_6_6
    s = times.seconds["C1C2"]["success"]
    assert (s.n, s.median, s.q1, s.q3) == (5, 3.0, 2.0, 6.0)
    f = times.seconds["C1C2"]["failure"]
    assert (f.n, f.median, f.q1, f.q3) == (3, 5.0, 4.5, 6.5)
    assert times.seconds["C0"]["success"].median == pytest.approx(0.004)
    xi_g = next(t for t in _part(agg, "transit") if t.variable == "xi_g")
    assert (xi_g.success.k, xi_g.success.n, xi_g.seconds.median, xi_g.length_rad.median) == (
        3, 4, 0.25, 3.0)
    easy = next(r for r in grasps.at("statics", "easy") if r.task == "screw_driving")
    assert (easy.counts["C0"], easy.counts["C2"]) == (8, 7)
    thesis = next(r for r in grasps.at("thesis") if r.task == "screw_driving")
    assert (thesis.counts["C0"], thesis.counts["C2"]) == (3, 4)
    statics = next(s for s in grasps.scales if s.task == "screw_driving" and s.loads == "statics")
    assert statics.spread("C0").median == pytest.approx(1.35)  # of 0.6, 1.0, ..., 4.0
    assert statics.holding("C0", 1.0).k == 7 and statics.holding("All", 1.0).k == 3
    solve = _part(agg, "solve")
    rej = next(s for s in solve if s.engine == "rejection")
    assert (rej.solved.k, rej.solved.n, rej.tally.failed, rej.total_seconds.median) == (
        3, 4, 1, 2.5)
    assert rej.counts["sampling"].mean == 2.5
    ada = next(s for s in solve if s.engine == "adaptive")
    assert (ada.solved.k, ada.solved.n, ada.tally.timeouts) == (1, 2, 1)
    (ik,) = _part(agg, "ik")
    assert (ik.solved.k, ik.solved.n, ik.seconds.median) == (9, 10, pytest.approx(0.005))
    assert ik.total_per_solved == pytest.approx(0.045 / 9)  # all solve time / solved
    (bi,) = _part(agg, "birrt")
    assert (bi.success.k, bi.success.n, bi.length_rad.median) == (2, 3, 3.0)
    assert bi.problem == "knife_cutting/transit"
    (fo,) = _part(agg, "follow")
    assert (fo.success.k, fo.success.n, fo.tally.errors, fo.frechet_m.median) == (
        1, 2, 1, 0.001)
    assert sum(s.n for s in agg.status) == len(fixture_records())


# ----------------------------------------------------------------------------- tables


def test_table_6_1_beside_the_thesis(tables: dict[str, Table]) -> None:
    t = tables["table_6_1"]
    # 7 of 8: p = 0.875, centre = (0.875 + 0.2400912) / 1.4801824 = 0.753347,
    # half = 1.324137 · sqrt(0.0136719 + 0.0150057) = 1.324137 · 0.169345 = 0.224235
    # -> [0.529112, 0.977583]: "53-98 %"
    assert wilson(7, 8) == pytest.approx((0.529112, 0.977583), abs=2e-6)
    assert _cell(t, "C0 (ours / thesis)", "screw_driving") == (
        "7/8 (88 %, 95 % CI 53-98 %) / 500 (100 %)")
    assert _cell(t, "All (ours / thesis)", "screw_driving").startswith("3/8 (38 %")
    assert _cell(t, "Not measured", "screw_driving") == "1 error, 1 timeout, 1 missing"
    assert _cell(t, "C0 eq. 4.1 (ours / thesis)", "screw_driving").startswith("3/8 (38 %")
    # only the tasks with records, in the thesis's order, by statics then the thesis's loads
    assert [(r[0], r[1].split()[0]) for r in t.rows] == [
        ("screw_driving", "statics"), ("screw_driving", "thesis"),
        ("hammer_pulling", "statics"), ("hammer_pulling", "thesis")]


def test_the_other_tables(tables: dict[str, Table]) -> None:
    t66 = tables["table_6_6"]
    assert _cell(t66, "C1 and C2 success", "screw_driving") == "3.00 s [2.00, 6.00] (n=5) / 2.14 s"
    assert _cell(t66, "C0 failure", "screw_driving").endswith("/ -")  # the thesis's "-"
    t63 = tables["table_6_3_knife_cutting"]
    assert _cell(t63, "w0", "hard") == "5.00 ± 1.00 / 6.23"
    assert _cell(t63, "w5", "hard") == "— / 6.76"  # the thesis has 6 layers, the fixture 3
    trials = tables["trials"]
    assert _row(trials, "grasps", "screw_driving")[2:8] == ["10", "8", "0", "1", "1", "1"]
    assert "timeout: ran past 60 s (1)" in _row(trials, "solve", "screw_driving")[8]
    fig = tables["fig_6_7_data"]
    assert _cell(fig, "Solved", "screw_driving", "rejection") == "3/4 (75 %, 95 % CI 30-95 %)"
    assert _cell(fig, "Sampling (G, T)", "screw_driving", "rejection").endswith("/ × 2.44")
    assert _cell(fig, "Trials", "screw_driving", "adaptive") == "2 trials, 1 timeout"
    assert _cell(tables["transit_6_3"], "Found", "screw_driving", "xi_g").startswith("3/4")
    assert _cell(tables["ik"], "Time per solved target", "wrench_turning") == (
        "5.00 ms [3.00, 7.00]")
    assert _cell(tables["birrt"], "Problem", "knife_cutting") == "transit"
    assert _cell(tables["follow"], "Trials", "hammer_pulling") == "2 trials, 1 error"
    prov = tables["provenance"]
    assert any("0123456789abcdef" in r[1] for r in prov.rows)
    assert any(r[0] == "run (runs.jsonl)" and "run-fixture-1" in r[1] for r in prov.rows)


def test_formats() -> None:
    assert fmt_rate(Rate(45, 50)) == "45/50 (90 %, 95 % CI 79-96 %)"
    assert fmt_rate(Rate(0, 0)) == "0/0"
    assert fmt_spread(Spread.of([0.2, 0.3, 0.41, 0.52, 0.6])) == "0.41 s [0.30, 0.52]"
    assert fmt_spread(Spread.of([1e-4, 2e-4, 3e-4, 4e-4, 5e-4]), n=True) == (
        "0.00030 s [0.00020, 0.00040] (n=5)")
    assert fmt_spread(Spread.of([])) == "—"


def test_markdown_csv_latex_files_hold_the_numbers(built: dict[str, Any], store: Path) -> None:
    out = store / "report"
    md = (out / "table_6_1.md").read_text()
    assert "7/8 (88 %, 95 % CI 53-98 %) / 500 (100 %)" in md
    assert "7/8 (88 %, 95 % CI 53-98 %)" in (out / "report.md").read_text()
    rows = list(csv.DictReader(io.StringIO((out / "table_6_1.csv").read_text())))
    sd = next(r for r in rows if r["task"] == "screw_driving")
    assert (sd["C0_k"], sd["C0_n"], sd["thesis_C0"], sd["errors"], sd["timeouts"]) == (
        "7", "8", "500", "1", "1")
    assert float(sd["C0_lo"]) == pytest.approx(0.529112, abs=1e-6)
    tex = (out / "table_6_1.tex").read_text()
    assert r"7/8 (88 \%, 95 \% CI 53-98 \%) / 500 (100 \%)" in tex
    assert r"\caption{Table 6.1" in tex and r"screw\_driving" in tex
    assert r"5.00 $\pm$ 1.00 / 6.23" in (out / "table_6_3_knife_cutting.tex").read_text()
    for key in ("trials", "table_6_6", "transit_6_3", "scales", "fig_6_7_data", "ik", "birrt",
                "follow", "provenance"):
        for ext in ("md", "csv", "tex"):
            assert f"{key}.{ext}" in built["files"] and (out / f"{key}.{ext}").stat().st_size
    assert not list(out.glob("*.tmp"))  # every write was atomic


def test_the_summary(built: dict[str, Any]) -> None:
    json.dumps(built)  # JSON-able
    sd = built["experiments"]["grasps"]["screw_driving"]
    assert {c: sd[f"Table 6.1 {c}"]["k"] for c in ("C0", "C1", "C2", "C3", "Kin", "Force",
                                                  "All")} == dict(C0=7, C1=6, C2=6, C3=6, Kin=5,
                                                                  Force=5, All=3)
    assert sd["Table 6.1 C0"]["n"] == 8  # of the grasps measured
    assert sd["Table 6.6 C1C2 success time"] == {"median": 3.0, "n": 5, "unit": "s"}
    assert built["trials"] == {"n": 32, "ok": 24, "failed": 3, "error": 3, "timeout": 2}
    assert built["by_experiment"]["solve"]["timeout"] == 1
    # only the figures of experiments with records (no slip or validate records here)
    assert built["figures"] == ["fig_timing", "fig_binding", "fig_layers", "fig_6_7"]
    assert {f"{k}.png" for k in built["figures"]} <= set(built["files"])
    assert built["seconds"] > 0


# ----------------------------------------------------------------------------- figures


def _colours(path: Path) -> tuple[tuple[int, int], int]:
    """(height, width) of the PNG and how many distinct colours its pixels have."""
    from matplotlib.image import imread

    px = np.ascontiguousarray((imread(path)[..., :3] * 255).round().astype(np.uint8))
    packed = (px[..., 0].astype(np.uint32) << 16) | (px[..., 1].astype(np.uint32) << 8) \
        | px[..., 2]
    return px.shape[:2], len(np.unique(packed))


def test_figures_are_pngs_that_are_not_blank(built: dict[str, Any], store: Path) -> None:
    for key in built["figures"]:
        path = store / "report" / f"{key}.png"
        assert path.read_bytes()[:8] == PNG_MAGIC
        (h, w), colours = _colours(path)
        assert h > 200 and w > 300
        assert colours > 20, key  # axes, text, bars: many colours, not one


def test_a_store_of_one_experiment_reports_only_it_and_a_rebuild_drops_what_is_gone(
        tmp_path: Path) -> None:
    from tests.fixtures_store import _write

    store = _write(tmp_path / "s", fixture_records(), [])
    out = tmp_path / "rep"
    first = build_report(store, out)
    assert (out / "fig_6_7.png").exists() and (out / "follow.md").exists()
    (out / "mine.txt").write_text("the user's own file")
    _write(store, [r for r in fixture_records() if r.experiment == "grasps"], [])
    second = build_report(store, out)
    assert second["figures"] == ["fig_timing", "fig_binding"]
    assert not (out / "fig_6_7.png").exists() and not (out / "follow.md").exists()
    assert (out / "mine.txt").exists()  # only what a build wrote is removed
    assert set(second["files"]) < set(first["files"])


# ----------------------------------------------------------------------------- HTML


def test_the_html_page_has_every_table_and_figure(built: dict[str, Any], store: Path,
                                                  tables: dict[str, Table]) -> None:
    page = (store / "report" / "report.html").read_text()
    for t in tables.values():
        assert f"<h2>{html.escape(t.title)}</h2>" in page, t.title
    imgs = re.findall(r"<img [^>]*>", page)
    assert len(imgs) == len(built["figures"])
    assert all('src="data:image/png;base64,' in i for i in imgs)
    assert not re.search(r"""(src|href)=["']?(https?:)?//""", page)  # nothing fetched
    assert "<script" not in page and "<link" not in page
    assert "1 error, 1 timeout, 1 missing" in page  # failed and missing trials shown
    assert "ok, 3 failed, 3 error, 2 timeout" in page


# ----------------------------------------------------------------------------- errors


def test_a_missing_or_empty_store_is_a_clear_error(tmp_path: Path) -> None:
    with pytest.raises(ToolUseError, match="does not exist"):
        build_report(tmp_path / "nowhere")
    with pytest.raises(ToolUseError, match=r"no trials\.jsonl"):
        build_report(tmp_path)
    (tmp_path / "trials.jsonl").write_text("")
    with pytest.raises(ToolUseError, match="holds no trial"):
        build_report(tmp_path)


# ----------------------------------------------------------------------------- compare


def test_compare_flags_changes_whose_intervals_do_not_overlap() -> None:
    a = fixture_records()
    same = compare(a, a)
    assert all(r[-1] == "" for t in same[1:] for r in t.rows)
    assert all(r[2] == "0" for r in same[0].rows)  # no flags in the summary
    # B: every screw_driving grasp unstable (C0 0/8 vs 7/8: Wilson [0, 32 %] vs [53, 98 %])
    def unstable(res: Any) -> Any:
        scales = {k: v.model_copy(update={"C0": 0.5}) for k, v in res.scales.items()}
        return res.model_copy(update={"C0": False, "scales": scales})

    b = [r.model_copy(update={"result": unstable(r.result)})
         if r.experiment == "grasps" and r.task == "screw_driving" and r.result else r
         for r in a]
    tabs = {t.key: t for t in compare(a, b)}
    t = tabs["compare_grasps"]
    row = _row(t, "screw_driving", "Table 6.1 C0")
    assert row[2].startswith("7/8") and row[3].startswith("0/8") and row[-1] == FLAG
    assert row[4].startswith("+88 pp (95 % CI +")
    assert _row(t, "screw_driving", "Table 6.1 C1")[-1] == ""  # unchanged
    # a store without a task: numbers present in one store only
    c = [r for r in a if r.task != "hammer_pulling"]
    t = {t.key: t for t in compare(a, c)}["compare_follow"]
    assert _row(t, "hammer_pulling", "Found")[3] == "absent"
    assert _row(t, "hammer_pulling", "Found")[4] == "only in this store"


def test_build_report_with_a_comparison(store: Path, tmp_path: Path) -> None:
    out = build_report(store, tmp_path / "out", compare_root=store)
    assert "compare.md" in out["files"]
    assert "compare_grasps.csv" in out["files"]
    assert "Comparison" in (tmp_path / "out" / "report.html").read_text()


# ----------------------------------------------------------------------------- Chromium


def _chromium(args: list[str], profile: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        ["chromium", "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
         "--no-first-run", "--disable-background-networking", "--disable-component-update",
         "--disable-sync", f"--user-data-dir={profile}", *args],
        capture_output=True, text=True, timeout=180, check=False)


@pytest.mark.skipif(shutil.which("chromium") is None,
                    reason="Debian's chromium is not installed (.ci/run installs it)")
def test_headless_chromium_renders_the_page(built: dict[str, Any], store: Path,
                                            tables: dict[str, Table], tmp_path: Path) -> None:
    url = (store / "report" / "report.html").resolve().as_uri()
    shot = tmp_path / "report.png"
    run = _chromium([f"--screenshot={shot}", "--window-size=1200,3000", url], tmp_path / "p1")
    assert shot.exists(), run.stderr[-2000:]
    assert shot.read_bytes()[:8] == PNG_MAGIC
    size, colours = _colours(shot)
    assert size == (3000, 1200)
    assert colours > 50  # text, tables and figures: not blank
    dom = _chromium(["--dump-dom", url], tmp_path / "p2").stdout
    assert dom.lstrip().lower().startswith("<html") or "<body" in dom
    for t in tables.values():
        assert html.escape(t.title, quote=False) in dom, t.title
    assert len(re.findall(r"<table>", dom)) == len(tables)
    imgs = re.findall(r"<img [^>]*>", dom)
    assert len(imgs) == len(built["figures"])
    assert all("data:image/png;base64," in i for i in imgs)
