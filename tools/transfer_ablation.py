"""Which setting of a backend makes it score like numba2d? The same genome and trial seeds as ``swarm2d
transfer`` (``SeedTree(0).trial_seeds(EVAL_GENERATION, n)``) on numba2d, on ``--backend`` (default
pymunk2d) and on ``--backend`` with chosen constructor arguments (default ``contact_friction=0``,
pymunk2d without contact friction; e.g. ``--backend pybullet3d --set wheel_friction=6.0``).

Prints per task and combined the median and mean on each variant and the kept fraction of the numba2d
median / mean. Usage: ``PYTHONPATH=$PWD python tools/transfer_ablation.py RUN [--trials 50]
[--backend pymunk2d] [--set contact_friction=0.0]``.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from swarm2d.commands.common import EVAL_GENERATION, task_names
from swarm2d.episode import EpisodeRunner
from swarm2d.runfiles import load_genome
from swarm2d.seeding import SeedTree


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("run")
    ap.add_argument("--trials", type=int, default=50)
    ap.add_argument("--backend", default="pymunk2d", help="the backend whose settings are varied")
    ap.add_argument("--set", action="append", default=None, metavar="KEY=VALUE",
                    help="constructor argument of --backend (JSON value); default contact_friction=0.0")
    args = ap.parse_args()
    pairs = [s.split("=", 1) for s in (args.set or ["contact_friction=0.0"])]
    kw = {k: json.loads(v) for k, v in pairs}
    experiment, genome, _ = load_genome(args.run)
    seeds = SeedTree(0).trial_seeds(EVAL_GENERATION, args.trials)
    b = args.backend
    label = b + " " + ",".join(f"{k}={v}" for k, v in kw.items())
    variants = {"numba2d": ("numba2d", {}), b: (b, {}), label: (b, kw)}
    names = task_names(experiment) + ["combined"]
    scores = {}
    for label, (b, k) in variants.items():
        t0 = time.process_time()
        runner = EpisodeRunner(experiment, b, backend_kwargs=k)
        rows = []
        for s in seeds:
            sc = runner.run(genome, s).scores
            rows.append([*sc.per_task, sc.total])
        scores[label] = np.array(rows)
        print(f"# {label}: {time.process_time() - t0:.1f} s CPU", flush=True)
    ref = scores["numba2d"]
    print(f"{args.run}: {args.trials} trials")
    for j, n in enumerate(names):
        line = f"{n:<10}"
        for label, sc in scores.items():
            med, mean = np.median(sc[:, j]), np.mean(sc[:, j])
            rm = f"{med / np.median(ref[:, j]) * 100:.0f}%" if np.median(ref[:, j]) > 0 else "n/a"
            rM = f"{mean / np.mean(ref[:, j]) * 100:.0f}%" if np.mean(ref[:, j]) > 0 else "n/a"
            line += f" | {label}: med {med:.4f} ({rm}) mean {mean:.4f} ({rM})"
        print(line)


if __name__ == "__main__":
    main()
