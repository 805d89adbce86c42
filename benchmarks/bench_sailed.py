"""The default plan's tight turns as a vehicle of the turning radius sails them, on every benchmark world.

``usvplan plan`` sails each stretch of the route that turns tighter than the
vehicle's turning radius with a model vehicle (:mod:`usvplan.sailed`: pure
pursuit, constant speed, curvature at most 1 / radius) and reports how far
it strays from the route and how near the true obstacles it then comes
(``report.json`` ``turning.sailed_at_radius``). This plans bench_global's
worlds as bench_global does (S = 283 m, the default layout) and prints that
block for each, beside the route's length, coverage and own clearance.

Usage::

    python benchmarks/bench_sailed.py                      # every world but the Dalian region
    python benchmarks/bench_sailed.py --worlds harbour,fjord
    python benchmarks/bench_sailed.py --worlds builtin-dart --options "-r 10"   # options after the world's own

The NOAA worlds are skipped, saying so, when the shared data are absent.
Figures are quoted in ``docs/benchmarks.md``.
"""

from __future__ import annotations

import argparse
import json
import shlex
import subprocess
import sys
import tempfile
from pathlib import Path

from bench_global import WORLDS

DEFAULT = [name for name in WORLDS if not name.startswith("dalian-region")]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", default=",".join(DEFAULT))
    ap.add_argument("--options", default="", help="more usvplan plan options, after each world's own (the last of an option given twice wins)")
    args = ap.parse_args()
    print("| world | route km | coverage % | safety m | route clearance m | tight turns | sailed: farthest off the route m | sailed: clearance m | "
          "nearer than the safety distance |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for name in args.worlds.split(","):
        area, chart, extra = WORLDS[name]
        if not str(chart).startswith("builtin:") and not Path(chart).exists():
            print(f"skipping {name}: {chart} not found (set USVPLAN_SHARED_DATA)", file=sys.stderr)
            continue
        with tempfile.TemporaryDirectory() as tmp:
            cmd = [sys.executable, "-m", "usvplan", "plan", str(area), "--chart", str(chart), "--spacing", "283", *extra,
                   *shlex.split(args.options), "--out", tmp, "--formats", "report", "-q"]
            proc = subprocess.run(cmd, capture_output=True, text=True, check=False, cwd=tmp)
            if proc.returncode not in (0, 3):
                raise SystemExit(f"{name}: usvplan failed ({proc.returncode}): {proc.stderr.strip()}")
            rep = json.loads((Path(tmp) / "report.json").read_text())
        sa, safety = rep["turning"]["sailed_at_radius"], rep["safety"]
        print(f"| {name} | {rep['path']['length_m'] / 1000.0:.2f} | {rep['coverage']['percent']:.2f} | {safety['safety_m']:g} | {safety['min_clearance_m']:.1f} | {sa['stretches']} | "
              f"{_m(sa['max_deviation_m'])} | {_m(sa['min_clearance_m'])} | {sa['stretches_within_safety']} |", flush=True)


def _m(value: float | None) -> str:
    """Metres to a tenth, or a dash where there is no tight stretch to measure."""
    return "-" if value is None else f"{value:.1f}"


if __name__ == "__main__":
    main()
