"""Microseconds per robot-step of the world: the sensor + IR-medium pass and the whole tick.

Layouts: the bundled thesis experiments, ``experiments/task_switching.json`` (experiment 1: 3 robots, 3
cubes, red orbiting + yellow light, 3 grey ground areas, the Appendix A sensors) and
``experiments/communication.json`` (experiment 2: 4 robots, red + yellow light in counterphase on a
clockwise orbit, IR communication, task sensor with the uninformed robots' perturbation).

* ``sense+medium``: per tick, the scripted step, the sensed WorldView, every sensor of the layout and the
  IR medium's links (one ``sense_worlds`` kernel call, which casts the rays a reading needs), and the
  medium's delivery, i.e. steps 1, 2 and 5 of the tick;
* ``tick``: the whole world tick (docs/world.md section 2) with a constant scripted controller;
* ``B > 1``: ``B`` worlds in one :class:`swarm2d.batch.WorldBatch` (one ``sense_worlds`` call for all
  worlds' sensors, rays and IR links; ``--batch``), the figures per robot-step of all worlds;
* ``rays``: rays cast per world-tick.

Timing: the thread's CPU time (the machine is shared), best of several chunks; the sensor pass averaged
over 8 states 40 ticks apart (ticks 60-340 of an episode driven along a gentle arc), since its cost depends
on where the robots are. Run ``python tools/bench_world.py``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from swarm2d.batch import WorldBatch
from swarm2d.config import load_experiment
from swarm2d.controller import ConstantController
from swarm2d.episode import EpisodeRunner
from swarm2d.world import World

#: the layouts benchmarked: the bundled thesis experiments, as ``swarm2d evolve`` runs them
LAYOUTS = (("exp1", "task_switching"), ("exp2", "communication"))


def make_worlds(experiment: str, backend: str, count: int) -> list[World]:
    """``count`` worlds of a bundled experiment (sensors in its topology's stimulus order)."""
    runner = EpisodeRunner(load_experiment(experiment), backend)
    return [runner.world] + [runner.make_world() for _ in range(count - 1)]


def _best(fn, reps: int, chunks: int = 7) -> float:
    """Best-of-chunks seconds per call."""
    fn()
    per = max(reps // chunks, 1)
    best = float("inf")
    for _ in range(chunks):
        t0 = time.thread_time()
        for _ in range(per):
            fn()
        best = min(best, (time.thread_time() - t0) / per)
    return best


def _over_states(fn, advance, reps: int, states: int = 8) -> float:
    """Seconds per call of ``fn`` averaged over ``states`` world states ``advance()`` moves between (each
    state's figure the best of 5 chunks): the sensor pass's cost depends on where the robots are."""
    total = 0.0
    for _ in range(states):
        advance()
        total += _best(fn, max(5 * reps // states, 5), chunks=5)
    return total / states


def _driver(world: World, rows: int) -> ConstantController:
    """Constant actions for ``rows`` robots of ``world``: a gentle arc, grasping, transmitting 0.5."""
    actions = {"joint_velocity_actuator": [0.6, 0.4]}
    if world.grasp is not None:
        actions["grasp_actuator"] = 1
    if world.transmitter is not None:
        actions["wireless_transmitter"] = [0.5] * world.transmitter.width
    return ConstantController(actions, rows)


def bench(name: str, experiment: str, backend: str, reps: int) -> dict:
    """Figures for one layout on one backend."""
    w = make_worlds(experiment, backend, 1)[0]
    n = w.n
    ctl = _driver(w, n)
    w.reset(np.random.SeedSequence(1), ctl)
    w.run(ctl, 20)
    msgs = np.full((n, w.transmitter.width), 0.5) if w.transmitter is not None else None

    def sense_pass():
        w.advance_scripted()
        view = w._sensed_view()
        w.sense(view)  # the fused pass also sets the medium's links for this view
        if w.medium is not None:
            w.medium.deliver(msgs, w.rngs.medium)

    t_sense = _over_states(sense_pass, lambda: w.run(ctl, 40), reps)
    t_tick = _best(lambda: w.tick(ctl), reps)
    w.sense(w._sensed_view())
    rays = w._plan.rays
    return {
        "layout": name,
        "backend": backend,
        "robots": n,
        "rays_per_tick": rays,
        "sense_us_per_robot_step": 1e6 * t_sense / n,
        "tick_us_per_robot_step": 1e6 * t_tick / n,
        "sense_us_per_tick": 1e6 * t_sense,
        "tick_us_per_tick": 1e6 * t_tick,
    }


def bench_batch(name: str, experiment: str, backend: str, size: int, reps: int) -> dict:
    """The same figures for ``size`` worlds of the layout in one :class:`swarm2d.batch.WorldBatch`."""
    wb = WorldBatch(make_worlds(experiment, backend, size))
    w0, n = wb.worlds[0], wb.n
    ctl = _driver(w0, size * n)
    wb.reset([np.random.SeedSequence([1, b]) for b in range(size)])
    for _ in range(20):
        wb.tick(ctl)
    msgs = np.full((size, n, w0.transmitter.width), 0.5) if w0.transmitter is not None else None

    def sense_pass():
        wb.advance_scripted()
        wb.sense()
        if w0.medium is not None:
            wb.deliver(msgs)

    def advance():
        for _ in range(40):
            wb.tick(ctl)

    t_sense = _over_states(sense_pass, advance, max(reps // size, 20))
    t_tick = _best(lambda: wb.tick(ctl), max(reps // size, 20))
    wb.sense()
    return {
        "layout": name,
        "backend": backend,
        "worlds": size,
        "robots": n,
        "rays_per_tick": float(wb.rays.mean()),
        "sense_us_per_robot_step": 1e6 * t_sense / (n * size),
        "tick_us_per_robot_step": 1e6 * t_tick / (n * size),
        "sense_us_per_tick": 1e6 * t_sense / size,
        "tick_us_per_tick": 1e6 * t_tick / size,
    }


def main(argv=None) -> list[dict]:
    """Print and return the figures for experiment 1 and 2 on kinematic and pymunk2d."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=3000)
    ap.add_argument("--backends", default="kinematic,pymunk2d")
    ap.add_argument("--batch", default="1,64", help="worlds per WorldBatch (1: one World, its own tick)")
    args = ap.parse_args(argv)
    rows = []
    print(
        f"{'layout':6} {'backend':10} {'B':>3} {'N':>2} {'rays':>5} {'sense+medium us/robot-step':>27} "
        f"{'tick us/robot-step':>19} {'sense us/tick':>14} {'tick us/tick':>13}"
    )
    for name, experiment in LAYOUTS:
        for backend in args.backends.split(","):
            for size in (int(b) for b in args.batch.split(",")):
                if size == 1:
                    r = {**bench(name, experiment, backend, args.reps), "worlds": 1}
                else:
                    r = bench_batch(name, experiment, backend, size, args.reps)
                rows.append(r)
                print(
                    f"{name:6} {backend:10} {size:>3} {r['robots']:>2} {r['rays_per_tick']:>5.0f} "
                    f"{r['sense_us_per_robot_step']:>27.2f} {r['tick_us_per_robot_step']:>19.2f} "
                    f"{r['sense_us_per_tick']:>14.1f} {r['tick_us_per_tick']:>13.1f}"
                )
    print("   B worlds in one WorldBatch: per-tick figures are per world (us per world-tick)")
    return rows


if __name__ == "__main__":
    main()
