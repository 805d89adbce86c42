"""The tour solvers on the chart-aware layout's own problems: the local search, LKH, and both (the default).

``benchmarks/bench_tour.py`` measures the solvers on synthetic rectangles;
this one on the problems the layout really poses (lane stretches sailed
either way, gap points) on the GSHHG test worlds: the layout is run once
per world (S = 283 m, 20 m cells, safety 20 m), every tour problem it
solves is kept, and each is then solved again by each method:

* ``local``: :func:`usvplan.order.tour.solve`, the local search;
* ``lkh-K``: :func:`usvplan.order.lkh.lkh_tour` with ``MAX_TRIALS = K``;
* ``best``: :func:`usvplan.order.best_tour` (both, the shorter kept), what
  the layout uses.

Costs are the transits of the tour (metres, exact by
:func:`usvplan.order.tour.tour_cost`), summed over the world's problems;
times are wall seconds summed the same way (one run each: the methods are
deterministic).

Usage::

    python benchmarks/bench_tour_layout.py                  # skerry, harbour, fjord, adriatic
    python benchmarks/bench_tour_layout.py --worlds fjord --trials 10,20,100

Figures are quoted in ``docs/benchmarks.md`` (issue 9).
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from pathlib import Path

from usvplan.forked import side_by_side
from usvplan.io.inputs import WorldRequest, load_world
from usvplan.order import Tour, TourProblem, best_tour, lkh_tour, solve
from usvplan.params import GridParams
from usvplan.sweep import SweepParams
from usvplan.sweep import layout as L

ROOT = Path(__file__).resolve().parent.parent
S = 283.0


def problems_of(name: str) -> list[TourProblem]:
    """Every tour problem the layout solves on the world, in order."""
    folder = ROOT / "tests/data/worlds" / name
    req = WorldRequest(area=str(folder / "area.geojson"), charts=(str(folder / "land.gpkg"),), grid=GridParams(resolution_m=20.0), safety_m=20.0)
    loaded = load_world(req)
    kept: list[TourProblem] = []

    def keeping(problem: TourProblem) -> Tour:
        kept.append(problem)
        return best_tour(problem)

    L.best_tour = keeping  # type: ignore[assignment]
    # Both directions laid here: a forked child's problems would be recorded in the child only.
    L.side_by_side = lambda tasks: side_by_side(tasks, workers=1)  # type: ignore[assignment]
    try:
        L.cell_layout(loaded.area_local, loaded.world, SweepParams(spacing_m=S), S / 2.0)
    finally:
        L.best_tour = best_tour  # type: ignore[assignment]
        L.side_by_side = side_by_side  # type: ignore[assignment]
    return kept


def methods(trials: list[int]) -> list[tuple[str, Callable[[TourProblem], Tour | None]]]:
    out: list[tuple[str, Callable[[TourProblem], Tour | None]]] = [("local", solve)]
    out += [(f"lkh-{k}", lambda p, k=k: lkh_tour(p, max_trials=k)) for k in trials]
    out.append(("best", best_tour))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", default="skerry,harbour,fjord,adriatic")
    ap.add_argument("--trials", default="20,100", help="LKH MAX_TRIALS values, comma-separated")
    args = ap.parse_args()
    trials = [int(k) for k in args.trials.split(",")]
    print("| world | problems | clusters | method | transits km | against local | s |")
    print("|---|---:|---|---|---:|---:|---:|")
    for name in args.worlds.split(","):
        problems = problems_of(name)
        sizes = f"{min(len(p.variants) for p in problems)}-{max(len(p.variants) for p in problems)}"
        base = None
        for label, run in methods(trials):
            total, secs = 0.0, 0.0
            for problem in problems:
                t = time.perf_counter()
                found = run(problem)
                secs += time.perf_counter() - t
                assert found is not None, f"{label} declined a layout problem"
                total += found.cost
            base = total if base is None else base
            print(f"| {name} | {len(problems)} | {sizes} | {label} | {total / 1000:.1f} | {100.0 * (total / base - 1.0):+.1f} % | {secs:.1f} |", flush=True)


if __name__ == "__main__":
    main()
