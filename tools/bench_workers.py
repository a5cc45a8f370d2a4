"""Generations with 1 and with K worker processes: wall time per generation and the speed-up.

Runs ``swarm2d evolve CONFIG --backend numba2d -n N --generations G`` (a subprocess per N, each in its own
temporary run directory) and reads each generation's ``wall_time_s`` from its ``history.csv``: the
generation's own time (the evaluation, ask and tell), without the start-up (imports, the workers'
numba caches), which the first generation of a ``-n N`` run also pays for its workers. The speed-up is
the ratio of the median per-generation times of generations 2..G. Both runs give the same history
(checked: the fitness columns must agree). On a machine with other jobs the figures are meaningless:
run it on idle cores.

Run ``python tools/bench_workers.py [--config communication] [--workers 2] [--generations 4]
[--set algorithm.population_size=100]`` (or ``python tools/bench.py workers``).
"""

from __future__ import annotations

import argparse
import csv
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def run(config: str, n: int, generations: int, sets: list[str], out: Path) -> tuple[list[dict], float]:
    """The history rows of one ``evolve -n n`` run and its whole wall time (start-up included), s."""
    cmd = [sys.executable, "-m", "swarm2d.cli", "evolve", config, "--backend", "numba2d", "-n", str(n),
           "--generations", str(generations), "--out", str(out)]
    for s in sets:
        cmd += ["--set", s]
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, env={**os.environ, "OMP_NUM_THREADS": "1"})
    wall = time.perf_counter() - t0
    with open(out / "history.csv", newline="") as f:
        return list(csv.DictReader(f)), wall


def main(argv: list[str] | None = None) -> list[dict]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default="communication")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--generations", type=int, default=4)
    ap.add_argument("--set", action="append", default=None,
                    help="config overrides (default: algorithm.population_size=100)")
    args = ap.parse_args(argv if argv is not None else [])
    sets = args.set if args.set is not None else ["algorithm.population_size=100"]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        hist = {}
        for n in (1, args.workers):
            h, wall = run(args.config, n, args.generations, sets, Path(tmp) / f"n{n}")
            per_gen = [float(r["wall_time_s"]) for r in h]
            hist[n] = h
            rows.append({"workers": n, "wall_s": wall, "first_s": per_gen[0],
                         "median_rest_s": statistics.median(per_gen[1:]) if len(per_gen) > 1 else per_gen[0]})
        same = all(a[k] == b[k] for a, b in zip(hist[1], hist[args.workers], strict=True)
                   for k in ("best", "mean", "median", "best_ever"))
    base = rows[0]["median_rest_s"]
    print(f"{args.config} on numba2d, {' '.join(sets)}, {args.generations} generations; same history: {same}")
    print(f"{'workers':>7s} {'whole run s':>11s} {'generation 1 s':>14s} {'median gen 2.. s':>16s} "
          f"{'speed-up':>8s}")
    for r in rows:
        print(f"{r['workers']:7d} {r['wall_s']:11.1f} {r['first_s']:14.1f} {r['median_rest_s']:16.2f} "
              f"{base / r['median_rest_s']:8.2f}")
    return rows


if __name__ == "__main__":
    main(sys.argv[1:])
