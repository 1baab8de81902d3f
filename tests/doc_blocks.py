"""The blocks of README.md and docs/*.md that quote results: each generated from the committed
stores (``results/``, ``results/quick/``), ``results/bench_work.json`` and the commands, so no
number is typed by hand. A block is the text between ``<!-- generated: NAME -->`` and
``<!-- end: NAME -->``; ``python -m tests.doc_blocks`` rewrites every block,
tests/test_doc_blocks.py fails when one differs from what the store and the code give now
(the time a live command prints of itself, ``in 2.0 s``, is shown as ``in … s``: it is the
machine's load, not a result).
"""

from __future__ import annotations

import contextlib
import io
import json
import re
import sys
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from rich.console import Console

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "results"
QUICK = RESULTS / "quick"
FILES = (ROOT / "README.md", ROOT / "docs" / "architecture.md", RESULTS / "README.md")
MARK = re.compile(r"(<!-- generated: (?P<name>[a-z0-9_]+) -->\n)(?P<body>.*?)"
                  r"(<!-- end: (?P=name) -->)", re.S)
TIMED = re.compile(r"\bin \d+(\.\d+)? s\b")
"""How long a command took to print (not a result): masked when blocks are compared."""
WIDTH = 320


@contextlib.contextmanager
def _captured() -> Iterator[io.StringIO]:
    """The commands' console (tooluse.cli.common.out) into a string, plain, WIDTH wide."""
    from tooluse.cli import common, results

    buf = io.StringIO()
    con = Console(file=buf, width=WIDTH, color_system=None, highlight=False)
    old = common.out, results.out
    common.out = results.out = con
    try:
        yield buf
    finally:
        common.out, results.out = old


def _console(*lines: str) -> str:
    body = "\n".join(line.rstrip() for text in lines for line in text.rstrip().splitlines())
    return f"```console\n{body}\n```\n"


def _analysis(root: Path = RESULTS) -> Any:
    from tooluse.bench.store import Store
    from tooluse.report.analysis import analyse

    store = Store(root)
    return analyse(store.records(), store.runs())


_CACHE: dict[str, Any] = {}


def analysis() -> Any:
    if "a" not in _CACHE:
        _CACHE["a"] = _analysis()
    return _CACHE["a"]


def _part(experiment: str) -> tuple[Any, Any]:
    found = analysis().part(experiment)
    assert found is not None, f"results/ has no {experiment} records"
    return found


def _view_tables(experiment: str, title: str) -> str:
    """The console tables of ``experiment`` over every record of it in results/."""
    from tooluse.cli.common import print_table

    v, agg = _part(experiment)
    with _captured() as buf:
        for t in v.console(agg):
            print_table(t)
    return f"{title}\n\n" + _console(buf.getvalue())


def _duration(seconds: float) -> str:
    m, s = divmod(round(seconds), 60)
    h, m = divmod(m, 60)
    return f"{h} h {m:02d} min" if h else f"{m} min {s:02d} s"


def _runs_text(runs: list[dict[str, Any]]) -> list[str]:
    starts = {r["run_id"]: r for r in runs if r.get("event") == "start"}
    out = []
    for end in (r for r in runs if r.get("event") == "end"):
        start = starts.get(end["run_id"], {})
        cmd = " ".join(start.get("argv", []))
        commit = str(start.get("code", {}).get("commit", "?"))[:7]
        out.append(f"`tooluse {cmd}` (commit `{commit}`, {end['ran']} trials in "
                   f"{_duration(end['wall_seconds'])})")
    return out


def store() -> str:
    """What results/ holds: trials, commits, machines, seeds, the invocations."""
    from tooluse.report.fmt import plural
    from tooluse.report.trials import provenance, total

    a = analysis()
    prov = provenance(a.records, a.runs)
    t = total(a.status)
    codes = ", ".join(f"`{str(c['code'].get('commit'))[:7]}`"
                      + (" (dirty)" if c["code"].get("dirty") else "") for c in prov["codes"])
    machines = "; ".join(f"{m['machine'].get('cpu', '?')}, {m['machine'].get('cores', '?')} "
                         f"cores, Python {m['machine'].get('python', '?')}"
                         for m in prov["machines"])
    seeds = ", ".join(str(s["seed"]) for s in prov["master_seeds"])
    exps = ", ".join(f"`{v.experiment}`" for v, _ in a.parts)
    return (f"`results/` holds {plural(t.n, 'trial')} ({t.ok} ok, {t.failed} failed, "
            f"{t.errors} error, {t.timeouts} timeout) of the experiments {exps}, made by "
            f"commit {codes} on {machines}, master seed {seeds}, by "
            + "; ".join(_runs_text(a.runs)) + ".\n")


def table_6_1() -> str:
    """Table 6.1's counts, ours / the thesis's, and C0 by eq. 4.1 (the console table)."""
    v, agg = _part("grasps")
    (t,) = v.console(agg)
    return _markdown(t)


def _markdown(t: Any, rows: list[list[str]] | None = None) -> str:
    """A report table as Markdown without its title (the prose around it says what it is)."""
    from tooluse.report.table import Table

    body = Table(t.key, "", t.columns, t.rows if rows is None else rows, t.notes).to_markdown()
    return body.split("\n", 2)[2]


def scales() -> str:
    """The critical load scales per task and load model: the median [quartiles] of s* of C0,
    C2 and all four, and the fraction of grasps holding the reference level."""
    from tooluse.report.fmt import fmt_rate, fmt_spread

    _, agg = _part("grasps")
    out = []
    for s in agg.scales:
        cells = [fmt_spread(s.spread(c), unit="×") for c in ("C0", "C2", "All")]
        held = " / ".join(fmt_rate(s.holding(c, 1.0), ci=False) for c in ("C0", "C2", "All"))
        out.append(f"| {s.task} | {s.loads} | " + " | ".join(cells) + f" | {held} |")
    ref = agg.scales[0].reference_level if agg.scales else "hard"
    return ("| task | loads | s* of C0 | s* of C2 | s* of all four | holding 1 × (C0 / C2 / "
            "all four) |\n|---|---|---|---|---|---|\n" + "\n".join(out) + "\n\n(s*: the "
            f"largest multiple of the `{ref}` work wrench a grasp holds, median [quartiles] "
            "over the grasps; `results/report/scales.md`.)\n")


def layers() -> str:
    """Table 6.3 in one line per task: IK solutions per layer found, and passing at each
    level (mean over layers and (G, T) pairs)."""
    _, agg = _part("layers")
    out = ["| task | IK solutions found per layer | " + " | ".join(
        f"passing at `{lv}`" for lv in agg[0].levels) + " |",
        "|---" * (len(agg[0].levels) + 2) + "|"]
    for r in agg:
        def mean(ms: list[Any]) -> str:
            vals = [m.mean for m in ms if m.mean is not None]
            return f"{sum(vals) / len(vals):.2f}" if vals else "—"

        out.append(f"| {r.task} | {mean(r.ik_solutions)} | "
                   + " | ".join(mean(r.passing[lv]) for lv in r.levels) + " |")
    return "\n".join(out) + "\n"


def plans() -> str:
    """Fig. 6.7's plans and §6.3's paths in numbers."""
    from tooluse.report.fmt import fmt_num

    _, solve = _part("solve")
    _, transit = _part("transit")
    solved = sum(r.solved.k for r in solve)
    tried = sum(r.solved.n for r in solve)
    medians = [r.total_seconds.median for r in solve
               if r.solved.k and r.total_seconds.median is not None]
    found = sum(t.success.k for t in transit)
    runs = sum(t.success.n for t in transit)
    return (f"Of {tried} plans (every task, engine and robot of the `solve` trials) "
            f"{solved} were solved and passed the re-check; the median time of a trial per task, "
            f"engine and robot that planned is {fmt_num(min(medians))}-{fmt_num(max(medians))} "
            f"s. Of {runs} "
            f"collision-free path plans (§6.3, the `transit` trials) {found} found a path.\n")


def slip_table() -> str:
    """The grasp models' confusion tables over every task (the report's, its pooled rows)."""
    v, agg = _part("slip")
    (t,) = v.tables(agg)
    return _markdown(t, [r for r in t.rows if r[0] == "all"])


def validate_table() -> str:
    """Plans executed in dynamics: the report's table."""
    v, agg = _part("validate")
    return _markdown(v.tables(agg)[0])


def validate_engines() -> str:
    """The same plans in PyBullet and MuJoCo and with identified inertias: the report's
    agreement table, and the largest peak over the torque check with either set of inertias
    against the model's reserve."""
    from tooluse.model.timing import MODEL_RESERVE

    v, agg = _part("validate")
    text = _markdown(next(t for t in v.tables(agg) if t.key == "validate_engines"))
    worst: dict[bool, float] = {}
    for e in agg.engines:
        for k, (_, hi) in e.over_check.items():
            urdf = k.endswith("/urdf")
            worst[urdf] = max(worst.get(urdf, -1.0), hi)
    if not worst:
        return text
    names = {True: "the URDF's", False: "the identified"}
    said = "; ".join(f"{names[urdf]} inertias {worst[urdf]:+.3f}" for urdf in (True, False)
                     if urdf in worst)
    return (f"{text}\n\nThe largest peak over the check, over the plans and tasks, with {said}; "
            f"`MODEL_RESERVE` is {MODEL_RESERVE:g}.")


def onset_tables() -> str:
    """The grasp models against the measured slip onsets, the creep check and the onsets of
    the two simulators: the report's tables (their notes say which model is chosen)."""
    from tooluse.report.experiments.onset import DEFAULT_THRESHOLD

    v, agg = _part("onset")
    text = "\n".join(_markdown(t) for t in v.tables(agg))
    factor = max((c.safety for c in agg.rows if c.model == "patches"
                  and c.threshold == DEFAULT_THRESHOLD and c.safety is not None), default=None)
    if factor is None:
        return text
    passing = []
    for task, recs in _grasp_scales().items():
        k = sum(s >= factor for s in recs)
        passing.append(f"{task} {k}/{len(recs)}")
    return text + (f"\nWith the patch model's safety factor ({factor:.2f}, its worst simulator "
                   f"at {DEFAULT_THRESHOLD:g} mm / degrees), the grasps of the `grasps` "
                   "experiment whose C0 scale by statics at `hard` reaches it: "
                   + ", ".join(passing) + ".\n")


def _grasp_scales() -> dict[str, list[float]]:
    """Per task (and robot), the C0 critical scales by statics of the ``grasps`` records."""
    out: dict[str, list[float]] = {}
    for r in analysis().records:
        if r.experiment == "grasps" and r.status == "ok":
            out.setdefault(r.task, []).append(float(r.result.scales["statics"].C0))
    return out


def solve_tables() -> str:
    return _view_tables("solve", "`tooluse bench solve` (and `--robot xarm6`, and "
                        "`--engines adaptive,adaptive:retries=2`) over the `solve` trials of "
                        "`results/`:")


def birrt_tables() -> str:
    return _view_tables("birrt", "The `birrt` trials of `results/` (what `tooluse bench birrt` "
                        "prints for them):")


def ik_tables() -> str:
    return _view_tables("ik", "The `ik` trials of `results/`:")


def follow_tables() -> str:
    return _view_tables("follow", "The `follow` trials of `results/`:")


def work_table() -> str:
    """``tooluse bench work``'s table from results/bench_work.json."""
    report = json.loads((RESULTS / "bench_work.json").read_text())
    commit = str(report["provenance"].get("commit", "?"))[:7]
    lines = ["| operation | median (ms) | weight (ms) | weight / median |", "|---|---|---|---|"]
    for r in report["operations"]:
        ratio = r["weight_over_measured"]
        lines.append(f"| {r['operation']} | {r['median_ms']:.4f} | {r['weight_ms']:.4f} | "
                     + ("—" if ratio is None else f"{ratio:.2f}") + " |")
    f = report.get("force_problem") or {}
    if f.get("batched_median_ms_per_case") is not None:
        lines.append(f"| the force problem ({f['load_model']}, {f['grasp_model']}), one case | "
                     f"{f['single_median_ms']:.4f} | — | — |")
        lines.append(f"| the force problem, per case in a batch of {f['batch']} (issue 20's "
                     f"target {f['target_ms']:g} ms) | {f['batched_median_ms_per_case']:.4f} | "
                     "— | — |")
    return f"`results/bench_work.json` (commit `{commit}`):\n\n" + "\n".join(lines) + "\n"


def report_output() -> str:
    """``tooluse report results`` as it prints (written elsewhere, shown as results/report)."""
    from typer.testing import CliRunner

    from tooluse.cli import app

    with tempfile.TemporaryDirectory() as tmp, _captured() as buf:
        res = CliRunner().invoke(app, ["report", str(RESULTS), "--out", tmp])
        assert res.exit_code == 0, res.output
        text = buf.getvalue().replace(tmp, "results/report").replace(str(RESULTS), "results")
    return masked(_console("$ tooluse report results", text))  # its own time is not a result


def validate_output() -> str:
    """``tooluse validate specs/`` as it prints."""
    from typer.testing import CliRunner

    from tooluse.cli import app

    res = CliRunner().invoke(app, ["validate", str(ROOT / "specs")])
    assert res.exit_code == 0, res.output
    return _console("$ tooluse validate specs/", res.output)


def quick_output() -> str:
    """``bench all --quick`` as it printed, from the committed quick store and its run."""
    from tooluse.bench.store import Store
    from tooluse.cli.results import RunSummary, print_run

    st = Store(QUICK)
    runs = st.runs()
    start = next(r for r in runs if r.get("event") == "start")
    end = next(r for r in runs if r.get("event") == "end" and r["run_id"] == start["run_id"])
    records = [r for r in st.records() if r.run_id == start["run_id"]]  # all it ran
    shown = start["argv"][start["argv"].index("--out") + 1]
    summary = RunSummary(Path(shown), start["experiments"], records, end["ran"],
                         start["selected"] - start["to_run"], end["wall_seconds"],
                         start["run_id"], start["code"])
    with _captured() as buf:
        print_run(summary, "bench all", headline_only=True)
    commit = str(start["code"].get("commit"))[:7]
    return (f"(`results/quick/`, commit `{commit}`, "
            f"{start['machine'].get('cores', '?')} cores)\n\n"
            + _console(f"$ tooluse {' '.join(start['argv'])}", buf.getvalue(),
                       f"next: tooluse report {shown}"))


BLOCKS: dict[str, Callable[[], str]] = {
    "store": store, "table_6_1": table_6_1, "scales": scales, "layers": layers,
    "plans": plans, "slip_table": slip_table, "validate_table": validate_table,
    "solve_tables": solve_tables, "birrt_tables": birrt_tables, "ik_tables": ik_tables,
    "follow_tables": follow_tables, "work_table": work_table, "report_output": report_output,
    "validate_output": validate_output, "quick_output": quick_output,
    "validate_engines": validate_engines, "onset_tables": onset_tables,
}
"""Every generated block by name."""


def blocks_in(text: str) -> list[tuple[str, str]]:
    """(name, body) of every block of ``text``."""
    return [(m.group("name"), m.group("body")) for m in MARK.finditer(text)]


def render(text: str) -> str:
    """``text`` with every block's body generated afresh."""
    return MARK.sub(lambda m: m.group(1) + BLOCKS[m.group("name")]() + m.group(4), text)


def masked(body: str) -> str:
    return TIMED.sub("in … s", body)


def main() -> int:
    for f in FILES:
        if f.exists():
            old = f.read_text(encoding="utf-8")
            new = render(old)
            if new != old:
                f.write_text(new, encoding="utf-8")
                print(f"rewrote {f.relative_to(ROOT)}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
