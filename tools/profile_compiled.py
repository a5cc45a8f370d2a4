"""Where a compiled numba2d episode spends its time: thread CPU time per phase of the tick.

:func:`swarm2d.compiled.run_ticks` runs every tick inside numba, where no profiler reaches. This tool
replays the same kernels in the same order from Python, one call per phase per tick over all ``B``
worlds (so the Python call overhead, a few microseconds per call, is spread over ``B * N`` robots), and
prints each phase's share in microseconds per robot-step. The per-world copies of the grasp phase run in
numpy here; the sum is therefore close to, not equal to, what :mod:`tools.bench_compiled` measures.

Run ``python tools/profile_compiled.py [communication|task_switching|...] [--batch 64] [--ticks 400]``.
"""

from __future__ import annotations

import argparse
import time
from collections import defaultdict

import numpy as np


def profile(config: str, batch: int, ticks: int, seed: int = 1) -> dict[str, float]:
    """Microseconds of thread CPU time per robot-step of each phase, over ``ticks`` ticks of ``batch``
    episodes of ``config`` on numba2d (random genomes, noise on)."""
    from neuro import _kernels as NK
    from neuro.topology import init_params
    from swarm2d import compiled as CM
    from swarm2d import tick_kernels as K
    from swarm2d.config import load_experiment
    from swarm2d.episode import EpisodeRunner
    from swarm2d.sensing.fused import sense_worlds
    from swarm2d.sensing.ir import deliver_batch
    from swarm2d.sensing.tables import SENSE_CAST

    ex = load_experiment(config)
    runner = EpisodeRunner(ex, "numba2d")
    runner.steps = ticks
    params = [init_params(ex.topology, np.random.default_rng([seed, b])) for b in range(batch)]
    times: dict[str, float] = defaultdict(float)
    original = CM.CompiledEpisode.run

    def timed_run(self):
        sc, se, net, dec, act, med, gr, ph, out = self._args
        flags = self.flags
        world, tables, rays, sensed, noise_blk, noise = se
        kargs, u_lo, u_hi = net
        state, opts = kargs[5], kargs[8]
        out_i, out_f, dec_blk, dec_u, uni, cat = dec
        (max_v, wheel_step, wheel_cols, wheel_a, speeds, grasp_a, tx_a, tx_scratch, messages, tx_blk, tx_u,
         levels, temperature, ov_robots, ov_values, ov_to_task, ov_on, num_tasks) = act
        med_blk, med_u, selected, cycle = med
        (cooldown, blocked, gflags, reach, drop_distance, cooldown_value, g_act, g_poses, g_cubes, g_carried,
         g_scratch, g_drop, g_dist, g_held) = gr
        robots, cubes, cube_vel, carried, holder, wheels, walls_p, params_ = ph
        B, N = robots.shape[0], robots.shape[1]
        R = B * N
        obs2 = sensed[0].reshape(R, -1)
        u = state[:, u_lo:u_hi]
        C = self._blocks["decoder"].shape[1]
        clock = time.thread_time

        def lap(name, t0):
            t1 = clock()
            times[name] += t1 - t0
            return t1

        for t in range(self.steps):
            tt = t % C
            t0 = clock()
            if tt == 0:
                self._fill(min(C, self.steps - t))
                t0 = lap("draws (numpy)", t0)
            K.scripted_batch(t, *sc)
            t0 = lap("scripted", t0)
            if flags[CM.F_NOISE]:
                noise[:, :] = noise_blk[:, tt, :]
            sense_worlds(SENSE_CAST, world, tables, rays, noise, sensed)
            t0 = lap("sense_worlds", t0)
            opts[3] += 1
            NK.ctrnn_step(obs2, *kargs)
            t0 = lap("ctrnn_step", t0)
            dec_u[:, :] = dec_blk[:, tt, :]
            CM.decode_outputs(u, out_i, out_f, dec_u, uni, cat, wheel_a, grasp_a, tx_a)
            t0 = lap("decode", t0)
            sp = speeds.reshape(R, 2)
            if flags[CM.F_WHEELS]:
                K.wheel_commands(wheel_a, max_v, wheel_step, wheel_cols, sp)
            msg = messages.reshape(R, messages.shape[2])
            if flags[CM.F_TX]:
                if flags[CM.F_QUANTIZE]:
                    tx_u[:] = tx_blk[:, tt, :].reshape(-1)
                K.tx_commands(tx_a, flags[CM.F_QUANTIZE] != 0, levels, temperature, tx_u, tx_scratch, msg)
                if ov_robots.shape[0] > 0:
                    K.override_messages(messages, ov_robots, ov_values, ov_to_task, ov_on, sc[7], num_tasks)
            t0 = lap("wheels+tx", t0)
            if flags[CM.F_MEDIUM]:
                if flags[CM.F_CYCLIC]:
                    cyc = int(cycle[0])
                    cycle[0] += 1
                else:
                    cyc = -1
                    med_u[:, :] = med_blk[:, tt, :]
                deliver_batch(sensed[1], messages, med_u, cyc, world[7], selected)
                t0 = lap("deliver", t0)
            if flags[CM.F_GRASP]:
                g_act[:, :] = grasp_a.reshape(B, N)
                if K.grasp_prepare_batch(g_act, carried, cooldown, flags[CM.F_CYCLES] != 0, reach, robots,
                                         cubes, blocked, gflags):
                    for b in np.flatnonzero(gflags):
                        g_poses[:, :] = robots[b]
                        g_cubes[:, :] = cubes[b]
                        g_carried[:] = carried[b]
                        CM.grasp_world_pass(b, g_act[b], g_poses, g_cubes, g_carried, blocked[b], cooldown[b],
                                            reach, drop_distance, cooldown_value, robots, cubes, cube_vel,
                                            carried, holder, params_, g_scratch, g_drop, g_dist, g_held)
                t0 = lap("grasp", t0)
            wheels[:, :, :] = speeds
            CM.step_worlds(robots, cubes, cube_vel, carried, holder, wheels, walls_p, params_)
            t0 = lap("step_worlds", t0)
            K.cube_free_batch(carried, world[2])
            K.store_xy_batch(t, robots, cubes, world[3], *out[:3])
            out[3][t] = sc[7]
            lap("store", t0)
        self.batch.t = self.steps

    CM.CompiledEpisode.run = timed_run
    try:
        runner.run_batch(params=params, seeds=[(seed, 0, b) for b in range(batch)])  # warm-up
        times.clear()
        runner.run_batch(params=params, seeds=[(seed, 1, b) for b in range(batch)])
    finally:
        CM.CompiledEpisode.run = original
    steps = batch * runner.n * ticks
    return {k: v * 1e6 / steps for k, v in times.items()}


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("configs", nargs="*", default=["communication", "task_switching"])
    ap.add_argument("--batch", type=int, default=64)
    ap.add_argument("--ticks", type=int, default=400)
    args = ap.parse_args(argv)
    for config in args.configs:
        res = profile(config, args.batch, args.ticks)
        total = sum(res.values())
        print(f"{config}: B = {args.batch}, {args.ticks} ticks, {total:.2f} us per robot-step in all")
        for k, v in sorted(res.items(), key=lambda kv: -kv[1]):
            print(f"  {k:16s} {v:6.3f}  {100 * v / total:5.1f} %")


if __name__ == "__main__":
    main()
