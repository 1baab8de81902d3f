"""A toy experiment's bench module, as a user adds one (tests/test_experiments.py): its result
model, its drafts and its run. No PyBullet: each trial draws a number from its seed; the
variants ``fail``, ``raise`` and ``hang`` fail, raise and run past their limit."""

from __future__ import annotations

import time

import numpy as np

from tooluse.bench.experiment import Context, Draft, Experiment, Outcome, Selection, Sized
from tooluse.bench.record import Result, TrialSpec


class ToyResult(Result):
    """One draw, uniform in [0, 1)."""

    draw: float


class ToyExperiment(Experiment):
    name = "toy"
    description = "draws a number per trial"
    Result = ToyResult
    time_limit_s = 0.5
    size = Sized(full=3, quick=2)

    def drafts(self, sel: Selection) -> list[Draft]:
        variants = ("ok", "fail", "raise", "hang") if sel.quick else ("ok",)
        return [Draft("", v, i, {"n": self.size.count(sel)}) for v in variants
                for i in range(self.size.count(sel) if v == "ok" else 1)]

    def run(self, spec: TrialSpec, ctx: Context) -> Outcome:
        draw = float(np.random.default_rng(spec.seed).random())
        if spec.variant == "fail":
            return Outcome(ToyResult(draw=draw), "failed", "nothing found", "C2")
        if spec.variant == "raise":
            raise ZeroDivisionError("division by zero")
        if spec.variant == "hang":
            while True:
                time.sleep(0.01)
        return Outcome(ToyResult(draw=draw))


EXPERIMENT = ToyExperiment()
