"""A fleet sharing an area: balance, completion time against one vehicle's, union coverage; parallel speed-up; Dask against the pool.

Each run is a fresh ``usvplan plan`` process; figures are read from the
reports it writes. For every world:

* one vehicle (the reference: its search time T1);
* fleets of 2, 4 and 8 like vehicles: completion time (the slowest
  vehicle's), its ratio to T1 / N (1.0 would be a perfect share with no
  extra transit), imbalance (slowest / fastest), union coverage.

On the Dalian region, also: 4 sub-areas planned with ``--jobs 1`` and
``--jobs 2`` (``--no-rebalance``, so each plans the same four tasks; wall
time, median of ``--repeats``), and ``--scheduler local`` against the pool,
file by file.

Usage::

    python benchmarks/bench_fleet.py                       # every world
    python benchmarks/bench_fleet.py --worlds dalian-bay --counts 2,4

Writes ``benchmarks/results/fleet.json`` and prints Markdown tables.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_global import WORLDS  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
FORMATS = "geojson,gpx,report"


def _plan(world: str, out: Path, *extra: str) -> float:
    area, chart, opts = WORLDS[world]
    cmd = [sys.executable, "-m", "usvplan", "plan", str(area), "--chart", str(chart), "--spacing", "283", *opts,
           "--formats", FORMATS, "--out", str(out), "--overwrite", "-q", *extra]
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True)
    return time.perf_counter() - t0


def fleet_row(world: str, n: int, t1_h: float, tmp: Path) -> dict[str, Any]:
    out = tmp / f"{world}-{n}"
    wall = _plan(world, out, "--vehicles", str(n), "--jobs", "2")
    f = json.loads((out / "report.json").read_text())["fleet"]
    return {
        "world": world, "vehicles": n, "completion_h": f["completion_h"], "vs_t1_over_n": f["completion_h"] / (t1_h / n),
        "imbalance": f["imbalance"], "union_coverage_pct": f["union_coverage_pct"], "rounds": f["split_rounds"],
        "first_imbalance": f["first_imbalance"], "by_round": f["imbalance_by_round"], "wall_s": round(wall, 1),
    }


def speedup(world: str, repeats: int, tmp: Path) -> dict[str, Any]:
    times: dict[int, list[float]] = {1: [], 2: []}
    for _ in range(repeats):
        for jobs in (1, 2):
            times[jobs].append(_plan(world, tmp / f"jobs{jobs}", "--vehicles", "4", "--jobs", str(jobs), "--no-rebalance"))
    m1, m2 = statistics.median(times[1]), statistics.median(times[2])
    return {"world": world, "jobs1_s": round(m1, 1), "jobs2_s": round(m2, 1), "speedup": round(m1 / m2, 2), "repeats": repeats}


def same_files(world: str, tmp: Path) -> dict[str, Any]:
    _plan(world, tmp / "pool", "--vehicles", "4", "--jobs", "2", "--no-rebalance")
    _plan(world, tmp / "dask", "--vehicles", "4", "--jobs", "2", "--no-rebalance", "--scheduler", "local")
    names = sorted(str(p.relative_to(tmp / "pool")) for p in (tmp / "pool").rglob("*") if p.suffix in (".geojson", ".gpx"))
    differ = [n for n in names if (tmp / "pool" / n).read_bytes() != (tmp / "dask" / n).read_bytes()]
    return {"world": world, "files": len(names), "differ": differ}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", default="dalian-bay,harbour,fjord,skerry,dalian-region")
    ap.add_argument("--counts", default="2,4,8")
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--speedup-world", default="dalian-region")
    args = ap.parse_args()
    rows, single = [], {}
    with tempfile.TemporaryDirectory() as tmp_s:
        tmp = Path(tmp_s)
        for world in args.worlds.split(","):
            if not WORLDS[world][1].exists():
                print(f"skipped {world}: {WORLDS[world][1]} not found", file=sys.stderr)
                continue
            wall = _plan(world, tmp / f"{world}-1")
            report = json.loads((tmp / f"{world}-1" / "report.json").read_text())
            t1 = report["path"]["duration_s"] / 3600
            single[world] = {"t1_h": t1, "coverage_pct": report["coverage"]["percent"], "wall_s": round(wall, 1)}
            for n in (int(c) for c in args.counts.split(",")):
                rows.append(fleet_row(world, n, t1, tmp))
                print(json.dumps(rows[-1]), file=sys.stderr)
        extra = {}
        if args.speedup_world:
            extra = {"speedup": speedup(args.speedup_world, args.repeats, tmp), "dask": same_files(args.speedup_world, tmp)}
    result = {"single": single, "fleets": rows, **extra}
    out = ROOT / "benchmarks/results/fleet.json"
    out.write_text(json.dumps(result, indent=2) + "\n")
    print("| world | vehicles | T1 h | completion h | completion / (T1/N) | imbalance | union coverage % | split rounds | wall s |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        t1 = single[r["world"]]["t1_h"]
        print(f"| {r['world']} | {r['vehicles']} | {t1:.2f} | {r['completion_h']:.2f} | {r['vs_t1_over_n']:.3f} | "
              f"{r['imbalance']:.3f} | {r['union_coverage_pct']:.2f} | {r['rounds']} | {r['wall_s']} |")
    if extra:
        s = extra["speedup"]
        print(f"\n4 sub-areas of {s['world']}: --jobs 1 {s['jobs1_s']} s, --jobs 2 {s['jobs2_s']} s: speed-up {s['speedup']} x "
              f"(median of {s['repeats']})")
        d = extra["dask"]
        print(f"LocalCluster against the pool: {d['files']} files, {len(d['differ'])} differ {d['differ']}")


if __name__ == "__main__":
    main()
