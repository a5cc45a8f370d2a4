"""SHA-1 digests of recorded episodes of every bundled config: the bar of a refactor (issue 18).

For each bundled experiment, each backend and three fixed random genomes, one episode is recorded
(``EpisodeRunner.run(record=True)``) with sensor noise switched on for every sector sensor, and its
scores and every trace array are hashed. Numbers must not move in a refactor: run this before and after
and compare the two files line by line::

    python tools/trace_digest.py --out /tmp/before.txt
    ... refactor ...
    python tools/trace_digest.py --out /tmp/after.txt && diff /tmp/before.txt /tmp/after.txt

``--steps N`` shortens every episode to N ticks (the scheduler's total follows), ``--backends`` picks
backends (default kinematic, pymunk2d, pybullet3d; numba2d may be added). Wall time of the full set on
one core: a few minutes.
"""

from __future__ import annotations

import argparse
import hashlib
import sys

import numpy as np


def _feed(h, obj) -> None:
    if obj is None:
        h.update(b"N")
    elif isinstance(obj, np.ndarray):
        h.update(f"{obj.dtype}{obj.shape}".encode())
        h.update(np.ascontiguousarray(obj).tobytes())
    elif isinstance(obj, (bool, int, float, str, np.floating, np.integer)):
        h.update(repr(obj).encode())
    elif isinstance(obj, dict):
        for k in sorted(obj, key=str):
            if k in ("wall_s", "wall_time_s"):
                continue
            _feed(h, k)
            _feed(h, obj[k])
    elif isinstance(obj, (list, tuple)):
        for x in obj:
            _feed(h, x)
    elif hasattr(obj, "__dataclass_fields__"):
        for name in obj.__dataclass_fields__:
            if name not in ("wall_s", "meta"):
                _feed(h, getattr(obj, name))
    else:
        h.update(repr(obj).encode())


def _noisy_overrides(raw: dict, steps: int | None) -> list[str]:
    sets = []
    for name, obj in raw["world"]["objects"].items():
        for sensor, params in (obj.get("sensors") or {}).items():
            if isinstance(params, dict) and ("n_sectors" in params or "range" in params):
                sets.append(f"world.objects.{name}.sensors.{sensor}.noise_sigma=0.05")
        if obj.get("type") == "task_scheduler" and steps:
            sets.append(f"world.objects.{name}.params.total_timesteps={steps}")
    if steps:
        sets.append(f"algorithm.evaluation_steps={steps}")
    return sets


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", help="write the digests here (default: stdout)")
    ap.add_argument("--steps", type=int, default=None, help="episode length override")
    ap.add_argument("--backends", default="kinematic,pymunk2d,pybullet3d")
    ap.add_argument("--genomes", type=int, default=3)
    args = ap.parse_args(argv)

    from neuro.topology import init_params
    from swarm2d.config import bundled_experiments, load_experiment, load_raw
    from swarm2d.episode import EpisodeRunner

    lines = []
    for cfg in sorted(bundled_experiments()):
        raw, _ = load_raw(cfg)
        sets = []
        for item in _noisy_overrides(raw, args.steps):  # sensors without a noise key keep none
            try:
                load_experiment(cfg, [*sets, item])
                sets.append(item)
            except Exception:  # noqa: BLE001 - that sensor has no noise_sigma
                pass
        ex = load_experiment(cfg, sets)
        print(f"{cfg}: {' '.join(sets)}", file=sys.stderr)
        for backend in args.backends.split(","):
            runner = EpisodeRunner(ex, backend)
            for g in range(args.genomes):
                params = init_params(ex.topology, np.random.default_rng([2026, g]))
                r = runner.run(params=params, seed=(11, g), record=True)
                h = hashlib.sha1()
                _feed(h, r.scores)
                _feed(h, r.trace)
                line = f"{cfg} {backend} genome{g} fitness={float(r.trace.fitness)!r} {h.hexdigest()}"
                print(line, file=sys.stderr, flush=True)
                lines.append(line)
            close = getattr(runner, "close", None)
            if close:
                close()
    text = "\n".join(lines) + "\n"
    if args.out:
        with open(args.out, "w") as f:
            f.write(text)
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
