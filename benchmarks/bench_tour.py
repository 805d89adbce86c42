"""Benchmark: the cluster-ordering GTSP solver against its greedy start, OR-Tools and LKH.

Instances (:func:`cells_instance`): ``n`` rectangular boustrophedon cells in a
square of side ``1000 sqrt(n)`` m, 100 to 500 m a side; each cell has 4
variants, entered at a corner and left at the corner its lane count fixes
(the adjacent corner for an even count, the opposite one for odd). Costs are
Euclidean between the 4 n corners and a start at the origin, except across 3
random "walls" (segments up to 0.4 of the side long), where a transit goes
round the nearer end of the wall. Seeded: the same command gives the same
instances.

Methods:

* ``greedy``: :func:`usvplan.order.tour.solve` with ``max_rounds=0``, the
  construction alone;
* ``usvplan``: :func:`~usvplan.order.tour.solve` with its defaults;
* ``ortools-descent``: OR-Tools routing, one node per variant, a mandatory
  ``AddDisjunction`` per cluster (exactly one variant visited), the arc cost
  from variant a to variant b ``cost[exit a, entry b]`` (so the cell's own
  entry-to-exit sweep is in the arcs), a free return to the depot (an open
  path); PATH_CHEAPEST_ARC then GREEDY_DESCENT with all default operators, to
  a local optimum (deterministic);
* ``ortools-gls-200``: the same, then GUIDED_LOCAL_SEARCH stopped after 200
  solutions (deterministic);
* ``ortools-gls-2s``: GUIDED_LOCAL_SEARCH stopped after 2 s (time-limited,
  so not deterministic);
* ``lkh``: LKH-3 (through elkai's ``_elkai.solve_problem``, to pass LKH's
  own parameters: RUNS = 1, SEED = 1, PRECISION = 1; deterministic) on the
  Noon-Bean transformation of the GTSP into an ATSP: each cluster's variants
  in a zero-cost cycle, an arc leaving variant v costing ``M`` plus the cost
  of leaving its successor in the cycle; LKH's default MAX_TRIALS (the
  dimension, 4 n + 1);
* ``lkh-100``: the same with MAX_TRIALS = 100.

OR-Tools and LKH take integer costs: metres, rounded. Every tour is costed
exactly by :func:`~usvplan.order.tour.tour_cost`. Times are wall seconds
(median of ``--repeats``) of the whole call, building the method's model
included; CPU seconds (this process) are given too, as the machine is
shared. A run longer than ``--slow`` seconds is not repeated; a method whose
run is estimated (from the previous size, by the growth of its time with n
measured while writing this: n^2 to n^3.5) to exceed ``--budget`` seconds is
skipped, and so is one whose package is missing
(``pip install ortools elkai``: they are not dependencies of usvplan).

Run: ``python benchmarks/bench_tour.py [--sizes 50 200 1000] [--repeats 3]``.
Writes ``benchmarks/results/bench_tour.json`` and ``bench_tour.md``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from usvplan.order.tour import TourProblem, solve, tour_cost

RESULTS = ROOT / "benchmarks" / "results"
Order = tuple[tuple[int, int], ...]


# --------------------------------------------------------------- instances


def cells_instance(n: int, seed: int, walls: int = 3) -> TourProblem:
    """``n`` cells of 4 corner variants each, a start at the origin, walls to go round (see the module doc)."""
    rng = np.random.default_rng(seed)
    side = 1000.0 * np.sqrt(n)
    centre = rng.uniform(0.0, side, (n, 2))
    half = rng.uniform(50.0, 250.0, (n, 2))
    sx, sy = np.array([-1.0, 1.0, 1.0, -1.0]), np.array([-1.0, -1.0, 1.0, 1.0])
    corners = np.stack([centre[:, :1] + sx * half[:, :1], centre[:, 1:] + sy * half[:, 1:]], axis=2)
    points = np.concatenate([corners.reshape(-1, 2), [[0.0, 0.0]]])
    cost = np.hypot(points[:, None, 0] - points[None, :, 0], points[:, None, 1] - points[None, :, 1])
    for _ in range(walls):
        a = rng.uniform(0.0, side, 2)
        cost = _round_wall(points, cost, a, a + rng.uniform(-0.4, 0.4, 2) * side)
    even = rng.random(n) < 0.5
    variants = []
    for c in range(n):
        leave = (1, 0, 3, 2) if even[c] else (2, 3, 0, 1)
        variants.append(tuple((4 * c + k, 4 * c + leave[k]) for k in range(4)))
    return TourProblem(cost, tuple(variants), len(points) - 1)


def _round_wall(points: np.ndarray, cost: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Costs with the transits that cross the segment a-b sent round its nearer end."""

    def side_of(u: np.ndarray, v: np.ndarray, w: np.ndarray) -> np.ndarray:
        return np.sign(
            (v[..., 0] - u[..., 0]) * (w[..., 1] - u[..., 1]) - (v[..., 1] - u[..., 1]) * (w[..., 0] - u[..., 0])
        )

    p, q = points[:, None, :], points[None, :, :]
    cross = (side_of(a, b, p) * side_of(a, b, q) < 0) & (side_of(p, q, a) * side_of(p, q, b) < 0)
    to_a, to_b = np.hypot(*(points - a).T), np.hypot(*(points - b).T)
    detour = np.minimum(to_a[:, None] + to_a[None, :], to_b[:, None] + to_b[None, :])
    return np.where(cross, np.maximum(cost, detour), cost)


# ----------------------------------------------------------------- methods


def run_greedy(problem: TourProblem) -> Order:
    return solve(problem, max_rounds=0).order


def run_usvplan(problem: TourProblem) -> Order:
    return solve(problem).order


def _variant_arcs(problem: TourProblem) -> tuple[list[tuple[int, int]], np.ndarray]:
    """Nodes (the depot, then every variant) and the costs between them, metres; back to the depot is free."""
    nodes = [(-1, 0)] + [(c, k) for c, ways in enumerate(problem.variants) for k in range(len(ways))]
    ent = np.array([problem.start or 0] + [problem.variants[c][k][0] for c, k in nodes[1:]])
    ext = np.array([problem.start or 0] + [problem.variants[c][k][1] for c, k in nodes[1:]])
    arcs = problem.cost[ext[:, None], ent[None, :]]
    if problem.start is None:
        arcs[0, :] = 0.0
    arcs[:, 0] = 0.0
    return nodes, arcs


def run_ortools(
    problem: TourProblem, metaheuristic: str, solutions: int | None = None, seconds: float | None = None
) -> Order:
    from ortools.constraint_solver import pywrapcp, routing_enums_pb2

    nodes, arcs = _variant_arcs(problem)
    manager = pywrapcp.RoutingIndexManager(len(nodes), 1, 0)
    routing = pywrapcp.RoutingModel(manager)
    transit = routing.RegisterTransitMatrix(np.rint(arcs).astype(np.int64).tolist())
    routing.SetArcCostEvaluatorOfAllVehicles(transit)
    for c in range(len(problem.variants)):
        # No penalty: exactly one of the cluster's variants is visited.
        routing.AddDisjunction([manager.NodeToIndex(v) for v, (cc, _) in enumerate(nodes) if cc == c])
    params = pywrapcp.DefaultRoutingSearchParameters()
    params.first_solution_strategy = routing_enums_pb2.FirstSolutionStrategy.PATH_CHEAPEST_ARC
    params.local_search_metaheuristic = getattr(routing_enums_pb2.LocalSearchMetaheuristic, metaheuristic)
    if solutions is not None:
        params.solution_limit = solutions
    if seconds is not None:
        params.time_limit.FromMilliseconds(int(seconds * 1000))
    found = routing.SolveWithParameters(params)
    if found is None:
        raise RuntimeError("OR-Tools found no solution")
    order = []
    index = found.Value(routing.NextVar(routing.Start(0)))
    while not routing.IsEnd(index):
        order.append(nodes[manager.IndexToNode(index)])
        index = found.Value(routing.NextVar(index))
    return tuple(order)


def run_lkh(problem: TourProblem, max_trials: int | None) -> Order:
    from elkai import _elkai  # type: ignore[import-not-found]

    nodes, arcs = _variant_arcs(problem)
    cluster = np.array([c for c, _ in nodes])
    size = len(nodes)
    base = np.rint(arcs).astype(np.int64)
    cycle = np.arange(size)
    for c in range(len(problem.variants)):
        members = np.flatnonzero(cluster == c)
        cycle[members] = np.roll(members, -1)
    # Noon-Bean: entering a cluster at v, the tour sails its cycle to v's
    # predecessor and leaves from there at v's cost, plus M for every cluster left.
    big = int(base.max()) * (len(problem.variants) + 2) + 1
    weights = base[cycle, :] + big
    weights[cluster[:, None] == cluster[None, :]] = 3 * big
    weights[np.arange(size), cycle] = np.where(cycle != np.arange(size), 0, 3 * big)
    np.fill_diagonal(weights, 0)
    # LKH's default MAX_TRIALS is the dimension (of the ATSP).
    trials = "" if max_trials is None else f"MAX_TRIALS = {max_trials}\n"
    params = f"RUNS = 1\nSEED = 1\nPRECISION = 1\n{trials}PROBLEM_FILE = :stdin:\n"
    text = f"TYPE : ATSP\nDIMENSION : {size}\nEDGE_WEIGHT_TYPE : EXPLICIT\nEDGE_WEIGHT_FORMAT : FULL_MATRIX\nEDGE_WEIGHT_SECTION\n"
    text += "\n".join(" ".join(map(str, row)) for row in weights.tolist()) + "\nEOF\n"
    tour = [v - 1 for v in _elkai.solve_problem(params, text)]
    tour = tour[tour.index(0) :] + tour[: tour.index(0)]
    visits = [nodes[v] for v in tour[1:]]
    order = [visit for before, visit in zip([(-2, 0), *visits], visits) if visit[0] != before[0]]
    if len(order) != len(problem.variants):
        raise RuntimeError("LKH's tour splits a cluster: M is too small")
    return tuple(order)


def methods(lkh_trials: list[int]) -> list[tuple[str, str | None, float, Callable[[TourProblem], Order]]]:
    """(name, package it needs, exponent of its time's growth with n for the budget, function)."""
    found: list[tuple[str, str | None, float, Callable[[TourProblem], Order]]] = [
        ("greedy", None, 2.0, run_greedy),
        ("usvplan", None, 2.0, run_usvplan),
        ("ortools-descent", "ortools", 3.5, lambda p: run_ortools(p, "GREEDY_DESCENT")),
        ("ortools-gls-200", "ortools", 3.5, lambda p: run_ortools(p, "GUIDED_LOCAL_SEARCH", solutions=200)),
        ("ortools-gls-2s", "ortools", 2.0, lambda p: run_ortools(p, "GUIDED_LOCAL_SEARCH", seconds=2.0)),
        ("lkh", "elkai", 3.0, lambda p: run_lkh(p, max_trials=None)),
    ]
    for trials in lkh_trials:
        found.append((f"lkh-{trials}", "elkai", 2.3, lambda p, t=trials: run_lkh(p, max_trials=t)))
    return found


# --------------------------------------------------------------------- run


def installed(package: str | None) -> bool:
    if package is None:
        return True
    try:
        __import__(package)
    except ImportError:
        return False
    return True


def measure(run: Callable[[TourProblem], Order], problem: TourProblem, repeats: int, slow: float) -> dict[str, Any]:
    walls, cpus, costs = [], [], []
    for _ in range(repeats):
        wall, cpu = time.perf_counter(), time.process_time()
        order = run(problem)
        walls.append(time.perf_counter() - wall)
        cpus.append(time.process_time() - cpu)
        costs.append(tour_cost(problem, order))
        if walls[-1] > slow:
            break
    return {
        "cost_m": statistics.median(costs),
        "costs_m": costs,
        "wall_s": statistics.median(walls),
        "cpu_s": statistics.median(cpus),
        "runs": len(walls),
    }


def benchmark(
    sizes: list[int], repeats: int, slow: float, budget: float, seed: int, only: list[str] | None, lkh_trials: list[int]
) -> tuple[list[dict[str, Any]], list[str]]:
    rows: list[dict[str, Any]] = []
    notes: list[str] = []
    last: dict[str, tuple[int, float]] = {}
    for n in sizes:
        problem = cells_instance(n, seed + n)
        found = []
        for name, package, growth, run in methods(lkh_trials):
            if only and name not in only:
                continue
            if not installed(package):
                notes.append(f"{name}: skipped, {package} is not installed (pip install {package})")
                continue
            if name in last and (guess := last[name][1] * (n / last[name][0]) ** growth) > budget:
                notes.append(f"{name} at {n} clusters: skipped, estimated {guess:,.0f} s, over the {budget:g} s budget")
                continue
            print(f"  {name} on {n} clusters...", file=sys.stderr, flush=True)
            row = {"method": name, "clusters": n, **measure(run, problem, repeats, slow)}
            last[name] = (n, row["wall_s"])
            found.append(row)
        rows += found
    return rows, notes


def machine() -> dict[str, Any]:
    model = next(
        (
            line.split(":", 1)[1].strip()
            for line in Path("/proc/cpuinfo").read_text().splitlines()
            if line.startswith("model name")
        ),
        platform.processor(),
    )
    versions = {"python": platform.python_version(), "numpy": np.__version__}
    for package in ("ortools", "elkai"):
        try:
            from importlib.metadata import version

            versions[package] = version(package)
        except Exception:  # noqa: BLE001 - a missing package has no version
            versions[package] = "not installed"
    return {"cpu": model, "cores": os.cpu_count(), "load_at_start": os.getloadavg(), "shared": True, **versions}


def table(rows: list[dict[str, Any]]) -> str:
    lines = [
        "| method | clusters | cost (m) | ratio to best | wall s (median) | CPU s | repeats | run |",
        "|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| {r['method']} | {r['clusters']} | {r['cost_m']:,.0f} | {r['ratio_to_best']:.4f} | {r['wall_s']:.2f}"
            f" | {r['cpu_s']:.2f} | {r['runs']} | {r['run']} |"
        )
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=int, nargs="+", default=[50, 200, 1000])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--slow", type=float, default=30.0, help="a run longer than this (s) is not repeated")
    ap.add_argument("--budget", type=float, default=900.0, help="skip a method estimated to run longer than this (s)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--only", nargs="+", help="run only these methods")
    ap.add_argument("--lkh-trials", type=int, nargs="+", default=[100], help="an lkh-N method for each N (MAX_TRIALS)")
    ap.add_argument(
        "--append", action="store_true", help="add to the results written before (same method and size replaced)"
    )
    args = ap.parse_args()
    command = " ".join(["python benchmarks/bench_tour.py", *sys.argv[1:]])
    rows, notes = benchmark(args.sizes, args.repeats, args.slow, args.budget, args.seed, args.only, args.lkh_trials)
    runs, before = [], []
    if args.append and (RESULTS / "bench_tour.json").exists():
        old = json.loads((RESULTS / "bench_tour.json").read_text())
        runs, before = old["runs"], old["results"]
    for row in rows:
        row["run"] = len(runs)
    runs.append({"command": command, "machine": machine(), "notes": notes})
    new = {(row["method"], row["clusters"]) for row in rows}
    rows = ranked([row for row in before if (row["method"], row["clusters"]) not in new] + rows, args.lkh_trials)
    print(table(rows))
    for note in notes:
        print(note)
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "bench_tour.json").write_text(json.dumps({"runs": runs, "results": rows}, indent=2) + "\n")
    (RESULTS / "bench_tour.md").write_text(summary(runs, rows))


def ranked(rows: list[dict[str, Any]], lkh_trials: list[int]) -> list[dict[str, Any]]:
    """Rows by size, then in the order of :func:`methods`, each with its cost over the best of its size."""
    names = [name for name, *_ in methods(lkh_trials)]
    for row in rows:
        row["ratio_to_best"] = row["cost_m"] / min(r["cost_m"] for r in rows if r["clusters"] == row["clusters"])
    return sorted(rows, key=lambda r: (r["clusters"], names.index(r["method"]) if r["method"] in names else len(names)))


def summary(runs: list[dict[str, Any]], rows: list[dict[str, Any]]) -> str:
    text = ["# Benchmark: cluster-ordering GTSP (`usvplan.order.tour.solve`)", ""]
    text.append("Instances and methods: the docstring of `benchmarks/bench_tour.py`. Commands (run = row's `run`):")
    text.append("")
    for number, run in enumerate(runs):
        info = run["machine"]
        load = ", ".join(f"{x:.2f}" for x in info["load_at_start"])
        versions = ", ".join(f"{k} {info[k]}" for k in ("python", "numpy", "ortools", "elkai"))
        text.append(f"{number}. `{run['command']}`: {info['cpu']}, {info['cores']} cores, shared with other work")
        text.append(f"   (load average at start {load}); {versions}.")
        text += [f"   - {note}" for note in run["notes"]]
    return "\n".join([*text, "", table(rows), ""])


if __name__ == "__main__":
    main()
