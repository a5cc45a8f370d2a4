"""Same genome, same trial seeds, recorded on several backends: where do the episodes part?

For a run directory (its best genome) this records ``--trials`` post-evaluation episodes (the seeds of
``swarm2d transfer``: ``SeedTree(0).trial_seeds(EVAL_GENERATION, n)``) with
``EpisodeRunner.run(..., record=True)`` on each backend and prints, per backend, over all robots, ticks
and trials:

* ``speed``: mean robot speed (units/s), and ``speed_free`` the same over ticks with no wall, robot or cube
  within 0.02 of contact;
* ``wall_frac``: fraction of robot-ticks in wall contact (the disc within 0.02 of a wall face), and
  ``speed_wall`` the mean speed there (how fast robots slide along walls);
* ``robot_contact_frac``: robot-ticks within 0.02 of another robot, ``speed_robot_contact`` the mean speed
  there;
* ``cube_contact_frac``: robot-ticks touching a free cube (centre distance <= 0.16 + 0.1 sqrt 2 + 0.02);
* ``cube_pushed``: mean path length of free cubes per episode (units, pushing and sliding);
* ``carry_frac``: robot-ticks carrying a cube; ``grasps``: grasps per episode;
* ``cube_vmax``: fastest free cube (units/s; a robot pushes at most 1.155), ``cube_fast_ticks``: free-cube
  ticks per episode faster than 1.3 units/s; ``drops`` per episode and ``drop_overlap_frac``, the fraction
  of drops whose pose (0.3 ahead of the carrier's pose before the drop tick) overlaps another cube
  (centres < 0.2) or a robot (< 0.26) at that tick;
* ``diverge_tick``: first tick at which any robot is 0.05 units from its numba2d track (median over trials);
* ``fitness`` per task (mean).

Usage: ``PYTHONPATH=$PWD python tools/transfer_traj.py RUN [--trials 10]
[--backends numba2d,pymunk2d,pybullet3d]``.
"""

from __future__ import annotations

import argparse

import numpy as np

from swarm2d.commands.common import EVAL_GENERATION
from swarm2d.episode import EpisodeRunner
from swarm2d.runfiles import load_genome
from swarm2d.seeding import SeedTree

R = 0.16          # robot radius
EPS = 0.02        # contact tolerance
HALF = 5.0 - 0.05  # inner wall face of the 10 x 10 arena with wall radius 0.05


def stats(traces, ref=None):
    out = {k: [] for k in ("speed", "speed_free", "wall_frac", "speed_wall", "cube_contact_frac",
                           "cube_pushed", "carry_frac", "grasps", "diverge_tick", "cube_vmax",
                           "cube_fast_ticks", "drops")}
    sp_all, free_all, wall_all, wallc, cubec, carry, n_all = [], [], [], 0, 0, 0, 0
    robc, rob_sp = 0, []
    for i, tr in enumerate(traces):
        dt = tr.dt_s
        p = tr.robot_pose[:, :, :2]
        v = np.linalg.norm(np.diff(p, axis=0), axis=2) / dt            # (T-1, N)
        q = p[1:]
        wall = (HALF - np.abs(q)).min(axis=2) <= R + EPS
        d_rr = np.linalg.norm(q[:, :, None] - q[:, None], axis=3)
        d_rr[:, np.arange(q.shape[1]), np.arange(q.shape[1])] = np.inf
        robot_c = d_rr.min(axis=2) <= 2 * R + EPS
        carried = tr.carried[1:]
        if tr.cube_pose.shape[1]:
            c = tr.cube_pose[1:, :, :2]
            free_c = np.ones(c.shape[:2], bool)
            for t in range(carried.shape[0]):
                for k in carried[t]:
                    if k >= 0:
                        free_c[t, k] = False
            d_rc = np.linalg.norm(q[:, :, None] - c[:, None], axis=3)
            d_rc = np.where(free_c[:, None, :], d_rc, np.inf)
            cube_c = d_rc.min(axis=2) <= R + 0.1 * np.sqrt(2) + EPS
            cp = tr.cube_pose[:, :, :2]
            step = np.linalg.norm(np.diff(cp, axis=0), axis=2)
            fc = np.ones(step.shape, bool)
            for t in range(tr.carried.shape[0] - 1):
                for k in np.concatenate([tr.carried[t], tr.carried[t + 1]]):
                    if k >= 0:
                        fc[t, k] = False
            out["cube_pushed"].append(float((step * fc).sum()))
            cv = step / dt
            out["cube_vmax"].append(float((cv * fc).max()))
            out["cube_fast_ticks"].append(float(((cv > 1.3) & fc).sum()))
            # drops: cube k leaves robot j between t and t+1; overlap with another cube or robot then
            for t in range(tr.carried.shape[0] - 1):
                for j, k in enumerate(tr.carried[t]):
                    if k >= 0 and tr.carried[t + 1, j] != k:
                        x, y, th = tr.robot_pose[t, j]
                        xy = np.array([x + 0.3 * np.cos(th), y + 0.3 * np.sin(th)])  # the drop pose
                        others = np.delete(tr.cube_pose[t, :, :2], k, axis=0)
                        dc = np.linalg.norm(others - xy, axis=1).min() if others.size else np.inf
                        dr = np.linalg.norm(tr.robot_pose[t, :, :2] - xy, axis=1).min()
                        out["drops"].append(float(dc < 0.2 or dr < R + 0.1))
            g = ((tr.carried[1:] >= 0) & (tr.carried[:-1] < 0)).sum()
            out["grasps"].append(float(g))
        else:
            cube_c = np.zeros_like(wall)
        free = ~(wall | robot_c | cube_c)
        sp_all.append(v.ravel())
        free_all.append(v[free])
        wall_all.append(v[wall])
        wallc += wall.sum()
        robc += robot_c.sum()
        rob_sp.append(v[robot_c])
        cubec += cube_c.sum()
        carry += (carried >= 0).sum()
        n_all += v.size
        if ref is not None:
            dev = np.linalg.norm(tr.robot_pose[:, :, :2] - ref[i].robot_pose[:, :, :2], axis=2).max(axis=1)
            idx = np.flatnonzero(dev > 0.05)
            out["diverge_tick"].append(float(idx[0]) if idx.size else float(dev.shape[0]))
    res = {"speed": np.concatenate(sp_all).mean(), "speed_free": np.concatenate(free_all).mean(),
           "wall_frac": wallc / n_all,
           "speed_wall": np.concatenate(wall_all).mean() if wallc else float("nan"),
           "robot_contact_frac": robc / n_all,
           "speed_robot_contact": np.concatenate(rob_sp).mean() if robc else float("nan"),
           "cube_contact_frac": cubec / n_all, "carry_frac": carry / n_all,
           "cube_pushed": np.mean(out["cube_pushed"]) if out["cube_pushed"] else float("nan"),
           "grasps": np.mean(out["grasps"]) if out["grasps"] else float("nan"),
           "cube_vmax": np.max(out["cube_vmax"]) if out["cube_vmax"] else float("nan"),
           "cube_fast_ticks": np.mean(out["cube_fast_ticks"]) if out["cube_fast_ticks"] else float("nan"),
           "drops": len(out["drops"]) / len(traces),
           "drop_overlap_frac": np.mean(out["drops"]) if out["drops"] else float("nan"),
           "diverge_tick": np.median(out["diverge_tick"]) if out["diverge_tick"] else float("nan")}
    fit = np.array([tr.per_task_fitness for tr in traces])
    for k in range(fit.shape[1]):
        res[f"fitness_task{k}"] = fit[:, k].mean()
    res["fitness_combined"] = np.mean([tr.fitness for tr in traces])
    return res


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("run")
    ap.add_argument("--trials", type=int, default=10)
    ap.add_argument("--backends", default="numba2d,pymunk2d,pybullet3d")
    args = ap.parse_args()
    experiment, genome, _ = load_genome(args.run)
    seeds = SeedTree(0).trial_seeds(EVAL_GENERATION, args.trials)
    names = args.backends.split(",")
    traces = {}
    res = {}
    for n in names:
        runner = EpisodeRunner(experiment, n)
        traces[n] = [runner.run(genome, s, record=True, record_activity=False).trace for s in seeds]
        res[n] = stats(traces[n], None if n == names[0] else traces[names[0]])
    print(f"{args.run}: {args.trials} recorded trials")
    print(f"{'':<20}" + "".join(f"{n:>12}" for n in names))
    for k in res[names[0]]:
        print(f"{k:<20}" + "".join(f"{res[n][k]:>12.4f}" for n in names))


if __name__ == "__main__":
    main()
