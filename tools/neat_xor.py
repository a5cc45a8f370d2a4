"""Measure NEAT on XOR: seeded runs of population 150, up to 150 generations (issue 5's criterion).

Usage::

    python tools/neat_xor.py                 # 100 runs, seeds 0..99, 2 worker processes
    python tools/neat_xor.py --runs 10 --jobs 1 --json out.json

Prints one line per run and a summary: runs solved (the issue asks for >= 95 of 100), mean evaluations to
the solution (whole generations, as the NEAT paper counts; it reports ~4,755), and mean hidden neurons and
enabled connections of the first solution found in each run. The setup and hyperparameters are
``neuro._neat_xor`` (see docs/neat.md).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from neuro._neat_xor import XOR_PARAMS, run_xor


def _run(seed_and_gens: tuple[int, int]) -> dict:
    seed, gens = seed_and_gens
    return run_xor(seed, XOR_PARAMS, generations=gens)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=100, help="number of seeded runs (seeds 0..runs-1)")
    ap.add_argument("--generations", type=int, default=150, help="generation limit per run")
    ap.add_argument("--jobs", type=int, default=2, help="worker processes (1 = in this process)")
    ap.add_argument("--json", default=None, help="also write the per-run results to this file")
    args = ap.parse_args(argv)
    tasks = [(s, args.generations) for s in range(args.runs)]
    t0 = time.perf_counter()
    if args.jobs > 1:
        with ProcessPoolExecutor(args.jobs) as ex:
            results = list(ex.map(_run, tasks))
    else:
        results = [_run(t) for t in tasks]
    wall = time.perf_counter() - t0
    for r in results:
        print(f"seed {r['seed']:3d}  solved {str(r['solved']):5s}  generations {r['generations']:3d}  "
              f"evaluations {r['evaluations']:6d}  hidden {r['hidden']}  connections {r['connections']}  "
              f"species {r['species']}")
    ok = [r for r in results if r["solved"]]
    print(f"\nXOR, population {XOR_PARAMS.population_size}, <= {args.generations} generations: "
          f"solved {len(ok)}/{len(results)}")
    if ok:
        ev = np.array([r["evaluations"] for r in ok])
        print(f"evaluations to solve: mean {ev.mean():.0f}, median {np.median(ev):.0f}, "
              f"min {ev.min()}, max {ev.max()} (NEAT paper: 4,755)")
        print(f"solutions: hidden neurons mean {np.mean([r['hidden'] for r in ok]):.2f} (paper 2.35), "
              f"enabled connections mean {np.mean([r['connections'] for r in ok]):.2f} (paper 7.48)")
    print(f"wall time {wall:.0f} s with {args.jobs} job(s)")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"params": XOR_PARAMS.to_dict(), "results": results}, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
