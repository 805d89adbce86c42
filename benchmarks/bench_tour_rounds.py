"""The layout's later tours: extended from the round before, against solved afresh, on each round's own problem.

A gap round adds a few gap points to the tour before it (or a check leaves
some out). The layout extends that tour (:func:`usvplan.order.extend`) and,
below :data:`usvplan.sweep.layout.EXTEND_MIN_PIECES` pieces, also solves
afresh (:func:`usvplan.order.best_tour`, LKH and the local search) and keeps
the shorter. This plans each world as ``bench_global`` does, in this
process with the directions one after the other (``USVPLAN_FORK=0``: a
forked child's tours would be kept in the child), keeps every problem the
layout extends a tour for, with the tour it extends, and solves each both
ways: transits (metres, :func:`usvplan.order.tour_cost`) and wall seconds.

Usage::

    python benchmarks/bench_tour_rounds.py                        # skerry, adriatic, builtin-sibenik
    python benchmarks/bench_tour_rounds.py --worlds harbour,fjord

Figures are quoted in ``docs/benchmarks.md`` (issue 9, stop 29).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from collections.abc import Callable

from bench_global import WORLDS

from usvplan.cli import main as usvplan_main
from usvplan.order import Tour, TourProblem, best_tour, extend
from usvplan.sweep import layout as L

#: A round's problem and the tour (of some of its pieces) the layout extends.
Round = tuple[TourProblem, list[tuple[int, int]]]


def rounds_of(name: str) -> list[Round]:
    """Every problem the layout extends a tour for on the world, in order, with that tour."""
    area, chart, extra = WORLDS[name]
    kept: list[Round] = []

    def keeping(problem: TourProblem, previous: list[tuple[int, int]]) -> Tour:
        kept.append((problem, list(previous)))
        return extend(problem, previous)

    L.extend = keeping  # type: ignore[assignment]
    try:
        with tempfile.TemporaryDirectory() as tmp:
            code = usvplan_main(["plan", str(area), "--chart", str(chart), "--spacing", "283", *extra, "--out", tmp, "--formats", "report", "-q"])
    finally:
        L.extend = extend  # type: ignore[assignment]
    if code not in (0, 3):
        raise SystemExit(f"{name}: usvplan failed ({code})")
    return kept


def timed(run: Callable[..., Tour], *args: object) -> tuple[Tour, float]:
    t = time.perf_counter()
    found = run(*args)
    return found, time.perf_counter() - t


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", default="skerry,adriatic,builtin-sibenik")
    args = ap.parse_args()
    os.environ["USVPLAN_FORK"] = "0"
    print("| world | round | pieces | extended km | afresh km | afresh against extended | extended s | afresh s |")
    print("|---|---:|---|---:|---:|---:|---:|---:|")
    for name in args.worlds.split(","):
        for k, (problem, previous) in enumerate(rounds_of(name), start=1):
            ext, ext_s = timed(extend, problem, previous)
            fresh, fresh_s = timed(best_tour, problem)
            print(f"| {name} | {k} | {len(previous)} to {len(problem.variants)} | {ext.cost / 1000:.2f} | {fresh.cost / 1000:.2f} | "
                  f"{100.0 * (fresh.cost / ext.cost - 1.0):+.1f} % | {ext_s:.2f} | {fresh_s:.2f} |", flush=True)


if __name__ == "__main__":
    main()
