"""Steps/s of swarm2d.env.SwarmVecEnv (robot-steps per CPU second; process CPU time, one core).

    python tools/bench_env.py [--config quick_communication] [--backend pymunk2d] [--envs 64] [--steps 300]

Random uniform actions (drawn outside the timed region); one warm-up episode compiles the kernels first.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from swarm2d.env import SwarmVecEnv


def bench(config: str, backend: str, envs: int, steps: int, reward: str) -> dict:
    overrides = [f"algorithm.evaluation_steps={steps}",
                 f"world.objects.task_scheduler.params.total_timesteps={steps}"]
    env = SwarmVecEnv(config, envs, backend, overrides=overrides, reward=reward)
    rng = np.random.default_rng(0)
    acts = []
    for _ in range(steps):
        a = {}
        for key, sp in env.action_spaces.items():
            if hasattr(sp, "n"):
                a[key] = rng.integers(0, sp.n, size=(envs, env.n_agents))
            else:
                a[key] = rng.uniform(sp.low, sp.high, size=(envs, env.n_agents, sp.shape[0]))
        acts.append(a)
    for rep in range(2):  # rep 0: warm-up
        env.reset(seed=rep)
        t0 = time.process_time()
        for a in acts:
            env.step(a)
        cpu = time.process_time() - t0
    env.close()
    return {"config": config, "backend": backend, "envs": envs, "steps": steps, "reward": reward,
            "cpu_s": cpu, "env_steps_per_s": envs * steps / cpu,
            "robot_steps_per_s": envs * steps * env.n_agents / cpu}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--config", default="quick_communication")
    ap.add_argument("--backend", default="pymunk2d")
    ap.add_argument("--envs", type=int, nargs="+", default=[1, 16, 64])
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--reward", nargs="+", default=["increment", "final"])
    args = ap.parse_args()
    for reward in args.reward:
        for B in args.envs:
            r = bench(args.config, args.backend, B, args.steps, reward)
            print(f"{r['config']:<22} {r['backend']:<10} B={B:<4} reward={reward:<9} {r['cpu_s']:7.2f} s "
                  f"CPU  {r['env_steps_per_s']:9.0f} env-steps/s  "
                  f"{r['robot_steps_per_s']:9.0f} robot-steps/s", flush=True)


if __name__ == "__main__":
    main()
