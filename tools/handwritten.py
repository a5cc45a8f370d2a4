"""What communication is worth on a layout: hand-written swarms of experiment 2 scored on the same trials.

Before evolving for emergent communication, ask whether the layout pays for it. This tool plays four
hand-written swarms (:func:`swarm2d.env.messenger_policy`'s vehicles) on the same trial seeds of a config
with the ``IR_receiver`` and ``wireless_transmitter`` of experiment 2, and prints the median (Q1, Q3) of
each task's fitness and of the per-trial geometric mean (Eq. 4.8):

* ``messenger``: the informed robot steers to its task's light and sends the task, the others decode it;
* ``muted``: the same with every receiver reading 0 (the uninformed robots then steer to any light);
* ``oracle``: every robot told the task (the config's ``stimuli_inhibition`` removed);
* ``still``: no robot moves (what the lights' passing alone scores);
* ``follower``: :func:`swarm2d.env.follower_policy`: the informed robot sends a beacon, the others steer
  toward the sectors that hear it (messages that say who knows, not the task).

``messenger - muted`` is what communication can earn there, ``oracle`` what the vehicles reach when it
is perfect. The figures of docs/results.md section 3 and docs/experiments.md section 3 come from it.

Run ``python tools/handwritten.py communication [--trials 30] [--backend numba2d] [--set PATH=VALUE ...]``.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Sequence

import numpy as np

POLICIES = ("messenger", "muted", "oracle", "still", "follower")


def _muted(policy: Callable) -> Callable:
    def play(env, observations):
        for obs in observations.values():
            obs["IR_receiver:msg"][:] = 0.0
        return policy(env, observations)
    return play


def _still(policy: Callable) -> Callable:
    def play(env, observations):
        out = policy(env, observations)
        for act in out.values():
            act["joint_velocity_actuator"] = np.zeros_like(act["joint_velocity_actuator"])
        return out
    return play


def play_trials(experiment, policy: Callable, seeds: Sequence, backend: str) -> np.ndarray:
    """``(trials, tasks + 1)``: each trial's per-task fitness and their geometric mean."""
    from swarm2d.env import SwarmParallelEnv
    from swarm2d.fitness import geometric_mean
    env = SwarmParallelEnv(experiment, backend=backend)
    rows = []
    for seed in seeds:
        obs, infos = env.reset(seed=seed)
        while env.agents:
            obs, _rewards, _terms, _truncs, infos = env.step(policy(env, obs))
        per_task = np.asarray(next(iter(infos.values()))["per_task"], dtype=np.float64)
        rows.append([*per_task, geometric_mean(per_task)])
    return np.array(rows)


def score(config: str, assignments: Sequence[str] = (), trials: int = 30, backend: str = "numba2d",
          policies: Sequence[str] = POLICIES) -> dict[str, np.ndarray]:
    """Per-trial scores ``(trials, tasks + 1)`` of each hand-written swarm on the seeds ``(1000, s)``."""
    from swarm2d.config import load_experiment
    from swarm2d.env import follower_policy, messenger_policy
    base = load_experiment(config).with_assignments(list(assignments))
    told = base.with_assignments(["world.objects.robotA.perturbations={}"])
    swarms = {"messenger": (base, messenger_policy), "muted": (base, _muted(messenger_policy)),
              "oracle": (told, messenger_policy), "still": (base, _still(messenger_policy)),
              "follower": (base, follower_policy)}
    seeds = [(1000, s) for s in range(trials)]
    return {name: play_trials(*swarms[name], seeds, backend) for name in policies}


def report(args) -> None:
    """Score and print (the body of :func:`main`, behind swarm2d's error boundary)."""
    results = score(args.config, args.assignments, args.trials, args.backend, args.policies)
    print(f"{args.config} {' '.join(args.assignments)}: {args.trials} trials on {args.backend}, "
          "median [Q1, Q3] per task and of the per-trial geometric mean")
    for name, per in results.items():
        q1, med, q3 = np.quantile(per, [0.25, 0.5, 0.75], axis=0)
        cells = "  ".join(f"{m:.3f} [{a:.3f}, {b:.3f}]" for a, m, b in zip(q1, med, q3, strict=True))
        print(f"  {name:10s} {cells}")
    if {"messenger", "muted"} <= set(results):
        gain = np.median(results["messenger"][:, -1]) - np.median(results["muted"][:, -1])
        print(f"  messages are worth {gain:+.3f} (messenger - muted, combined medians)")


def main(argv: list[str] | None = None) -> int:
    from swarm2d.errors import run_command
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("config")
    ap.add_argument("--trials", type=int, default=30)
    ap.add_argument("--backend", default="numba2d")
    ap.add_argument("--set", dest="assignments", action="append", default=[], metavar="PATH=VALUE")
    ap.add_argument("--policies", type=lambda s: s.split(","), default=list(POLICIES),
                    help="comma-separated, some of " + ", ".join(POLICIES))
    args = ap.parse_args(argv)
    unknown = sorted(set(args.policies) - set(POLICIES))
    if unknown:
        ap.error(f"--policies: unknown {', '.join(unknown)}; expected some of {', '.join(POLICIES)}")
    return run_command(report, args)


if __name__ == "__main__":
    raise SystemExit(main())
