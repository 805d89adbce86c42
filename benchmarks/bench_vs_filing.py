"""Today's default plan against the plan of the day issue 9 was filed, in one run: length and time.

Issue 9 asks for a plan "no slower than today's on the same world". Its
"today" is commit 575e7a2, the last before the chart-aware layout (whole-area
lanes, every charted obstacle met by the sensor). This checks that commit out
into a temporary git worktree and runs ``usvplan plan`` from it and from this
tree alternately, one fresh process per run, with the same options (S =
283 m; 20 m cells and safety 20 m on the GSHHG test worlds, 10 m on the Dalian
bay, ``--min-depth 2 --safety 15`` on the Annapolis ENC), and prints the
median wall time of each and their ratio.

Usage::

    python benchmarks/bench_vs_filing.py                  # every world, 3 runs each
    python benchmarks/bench_vs_filing.py --repeats 5 --worlds harbour,dalian-bay

Needs the repository's git history. Writes ``benchmarks/results/vs_filing.json``.
The NOAA ENC world is skipped, saying so, when the shared data are absent.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench_global import WORLDS as GLOBAL_WORLDS

ROOT = Path(__file__).resolve().parent.parent
#: The last commit before the chart-aware layout: the plan as it was when issue 9 was filed.
FILING_COMMIT = "575e7a2"
#: bench_global's worlds but the Dalian region (over 100 s a plan at the filing) and the built-in coastline (later).
WORLDS = ("skerry", "harbour", "fjord", "adriatic", "dalian-bay", "annapolis-enc")


def plan_args(name: str) -> list[str]:
    """The world's area, chart and options, as bench_global plans it."""
    area, chart, extra = GLOBAL_WORLDS[name]
    return [str(area), "--chart", str(chart), *extra]


def check_imports(code: Path) -> None:
    """Stop unless a run with ``PYTHONPATH=code`` imports the package at ``code`` (once per tree, before timing)."""
    where = subprocess.run([sys.executable, "-c", "import usvplan; print(usvplan.__file__)"], env=dict(os.environ, PYTHONPATH=str(code)),
                           capture_output=True, text=True, check=True, cwd=code.parent).stdout.strip()
    if not Path(where).resolve().is_relative_to(code.resolve()):
        raise SystemExit(f"the package imported is {where}, not the one at {code}")


def run(code: Path, args: list[str]) -> tuple[float, float]:
    """One plan with the package at ``code``: wall seconds and the route's length, metres."""
    env = dict(os.environ, PYTHONPATH=str(code))
    with tempfile.TemporaryDirectory() as tmp:
        t = time.perf_counter()
        # Run from elsewhere than this tree: ``-m`` puts the working directory first on the path.
        proc = subprocess.run([sys.executable, "-m", "usvplan", "plan", *args, "--spacing", "283", "--out", str(Path(tmp) / "out"), "--no-map", "-q"],
                              env=env, capture_output=True, text=True, check=False, cwd=tmp)
        wall = time.perf_counter() - t
        if proc.returncode not in (0, 3):
            raise SystemExit(f"usvplan at {code} failed ({proc.returncode}): {proc.stderr.strip()}")
        report = json.loads((Path(tmp) / "out" / "report.json").read_text())
    return wall, float(report["path"]["length_m"])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", default=",".join(WORLDS))
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks/results/vs_filing.json")
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        base = Path(tmp) / "filing"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "-q", str(base), FILING_COMMIT], check=True)
        try:
            for code in (base, ROOT):
                check_imports(code)
            for name in args.worlds.split(","):
                chart = Path(GLOBAL_WORLDS[name][1])
                if not chart.exists():
                    print(f"skipping {name}: {chart} not found (set USVPLAN_SHARED_DATA)", file=sys.stderr)
                    continue
                walls: dict[str, list[float]] = {"filing": [], "now": []}
                lengths: dict[str, float] = {}
                for _ in range(args.repeats):
                    # Alternated, so that a change in the machine's load falls on both.
                    for key, code in (("filing", base), ("now", ROOT)):
                        wall, lengths[key] = run(code, plan_args(name))
                        walls[key].append(wall)
                row = {"world": name, "filing_km": lengths["filing"] / 1000.0, "now_km": lengths["now"] / 1000.0,
                       "filing_s": statistics.median(walls["filing"]), "now_s": statistics.median(walls["now"]), "runs_s": walls}
                rows.append(row)
                print(f"{name}: {row['filing_s']:.1f} s -> {row['now_s']:.1f} s", file=sys.stderr, flush=True)
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(base)], check=False)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"filing_commit": FILING_COMMIT, "repeats": args.repeats, "cpus": os.cpu_count(), "rows": rows}, indent=2) + "\n")
    print("| world | route km at filing | route km now | time s at filing | time s now | now / filing |")
    print("|---|---:|---:|---:|---:|---:|")
    for r in rows:
        print(f"| {r['world']} | {r['filing_km']:.1f} | {r['now_km']:.1f} | {r['filing_s']:.1f} | {r['now_s']:.1f} | {r['now_s'] / r['filing_s']:.2f} |")


if __name__ == "__main__":
    main()
