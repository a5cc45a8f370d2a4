"""Scripted contact and motion probes, the same on every backend (issue 13 point 5, docs/world.md "transfer").

Each probe builds a fresh world through the Backend contract (10 x 10 arena walls, the default RobotSpec,
0.2-unit 0.1 kg cubes, physics step 0.02 s as the World uses), drives fixed wheel speeds and prints the
figures that decide whether a controller evolved on one backend behaves the same on another:

* ``free``: straight speed at full wheel speed (after 0.1 s and over 1 s) and turn rate spinning in place;
* ``push``: a robot driving into a cube head-on: robot and cube speed while pushing, the cube's slide
  after the robot stops, and the same with the cube 0.1 off the robot's axis (how far it slips aside);
* ``wall``: a robot driving into a wall at 45 degrees: its speed along the wall, its distance from it;
* ``robot``: a robot pushing an idle robot head-on: the pair's speed;
* ``spinup``: the speed per step from rest, and how long a full reversal takes;
* ``grasp``: the largest centre distance at which ``grasp`` succeeds.

Usage: ``PYTHONPATH=$PWD python tools/contact_probe.py [--backends numba2d,pymunk2d,pybullet3d]
[--wheel 15]``. Prints one table; units are config units, s and rad.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from backends import make_backend
from backends.base import RobotSpec, arena_walls

DT = 0.02


def _world(name: str, robots, cubes=()):
    b = make_backend(name, dt=DT)
    spec = RobotSpec()
    b.add_robots(spec, np.asarray(robots, dtype=float).reshape(-1, 3))
    if len(cubes):
        b.add_cubes(0.2, 0.1, np.asarray(cubes, dtype=float).reshape(-1, 3))
    b.add_walls(arena_walls(10.0, 10.0))
    return b, spec


def _run(b, wheels, steps):
    b.set_wheel_speeds(np.asarray(wheels, dtype=float))
    for _ in range(steps):
        b.step()


def free(name, w):
    b, spec = _world(name, [[-3.0, 0.0, 0.0]])
    _run(b, [[w, w]], 5)
    x5 = b.robot_poses()[0, 0] + 3.0
    _run(b, [[w, w]], 45)
    x50 = b.robot_poses()[0, 0] + 3.0
    b2, _ = _world(name, [[0.0, 0.0, 0.0]])
    _run(b2, [[w, -w]], 50)
    th = b2.robot_poses()[0]
    ideal = spec.wheel_radius * w
    return {"v_cmd": ideal, "v_0.1s": x5 / 0.1, "v_1s": x50 / 1.0,
            "spin_rad_s": _unwrap_spin(name, w), "spin_drift": float(np.hypot(th[0], th[1]))}


def _unwrap_spin(name, w):
    b, _ = _world(name, [[0.0, 0.0, 0.0]])
    b.set_wheel_speeds(np.array([[w, -w]]))
    prev, total = 0.0, 0.0
    for _ in range(50):
        b.step()
        th = b.robot_poses()[0, 2]
        total += math.remainder(th - prev, 2 * math.pi)
        prev = th
    return total / 1.0


def push(name, w, offset=0.0):
    # robot at x=-2 facing +x, cube just ahead (touching distance 0.16 + 0.1 + 0.04 gap)
    b, _ = _world(name, [[-2.0, 0.0, 0.0]], [[-2.0 + 0.30, offset, 0.0]])
    _run(b, [[w, w]], 25)                                     # 0.5 s: contact and steady push
    r0, c0 = b.robot_poses()[0].copy(), b.cube_poses()[0].copy()
    _run(b, [[w, w]], 50)                                     # 1 s of pushing
    r1, c1 = b.robot_poses()[0].copy(), b.cube_poses()[0].copy()
    _run(b, [[0.0, 0.0]], 100)                                # robot stops; the cube slides on
    c2 = b.cube_poses()[0].copy()
    r2 = b.robot_poses()[0].copy()
    return {"robot_v_push": (r1[0] - r0[0]) / 1.0, "cube_v_push": (c1[0] - c0[0]) / 1.0,
            "cube_y_after_1.5s": c1[1], "cube_dtheta": math.remainder(c1[2] - c0[2], 2 * math.pi),
            "gap_at_stop": c1[0] - r1[0] - 0.16 - 0.1, "slide_after_stop": c2[0] - c1[0],
            "robot_after_stop": r2[0] - r1[0]}


def wall(name, w):
    # inner wall face at x = 5 - wall_radius; robot heading 45 degrees into it
    b, _ = _world(name, [[4.3, 0.0, math.pi / 4]])
    _run(b, [[w, w]], 75)
    p0 = b.robot_poses()[0].copy()
    _run(b, [[w, w]], 50)
    p1 = b.robot_poses()[0].copy()
    wr = b.wall_radius
    return {"v_along_wall": (p1[1] - p0[1]) / 1.0, "v_free_component": 0.077 * w * math.sqrt(0.5),
            "gap_to_wall": (5.0 - wr) - p1[0] - 0.16, "theta_deg": math.degrees(p1[2])}


def wall_angles(name, w):
    """Heading after 1.5 s driving into the wall from 10, 30, 60 and 80 degrees (0 = facing it)."""
    out = {}
    for deg in (10, 30, 60, 80):
        b, _ = _world(name, [[4.3, 0.0, math.radians(deg)]])
        _run(b, [[w, w]], 75)
        p0 = b.robot_poses()[0].copy()
        _run(b, [[w, w]], 25)
        p1 = b.robot_poses()[0]
        out[f"theta_{deg}deg"] = math.degrees(p1[2])
        out[f"v_wall_{deg}deg"] = (p1[1] - p0[1]) / 0.5
    return out


def glance(name, w):
    """A robot grazing an idle robot 0.2 off its axis (1 s), and a cube 0.2 off its axis (1.2 s): headings
    and positions after."""
    b, _ = _world(name, [[-2.0, 0.0, 0.0], [-1.4, 0.2, 0.0]])    # an idle robot 0.2 off the axis
    _run(b, [[w, w], [0.0, 0.0]], 50)
    p1 = b.robot_poses().copy()
    b2, _ = _world(name, [[-2.0, 0.0, 0.0]], [[-1.6, 0.2, 0.0]])
    _run(b2, [[w, w]], 60)
    r, c = b2.robot_poses()[0], b2.cube_poses()[0]
    return {"graze_mover_theta_deg": math.degrees(p1[0, 2]), "graze_mover_y": p1[0, 1],
            "graze_idle_x": p1[1, 0], "graze_idle_y": p1[1, 1],
            "graze_idle_theta_deg": math.degrees(p1[1, 2]),
            "graze_robot_theta_deg": math.degrees(r[2]), "graze_robot_y": r[1],
            "graze_cube_x": c[0], "graze_cube_y": c[1], "graze_cube_theta_deg": math.degrees(c[2])}


def headon(name, w):
    """Two robots driving at each other at full speed, axes 0.1 apart (contact after ~0.2 s): headings and
    how far each got along its axis after 1 s (frictionless discs slide past each other)."""
    b, _ = _world(name, [[-0.5, 0.05, 0.0], [0.5, -0.05, math.pi]])
    _run(b, [[w, w], [w, w]], 50)
    p = b.robot_poses()
    return {"theta0_deg": math.degrees(p[0, 2]),
            "theta1_deg": math.degrees(math.remainder(p[1, 2] - math.pi, 2 * math.pi)),
            "x0": p[0, 0], "x1": p[1, 0], "y0": p[0, 1], "y1": p[1, 1]}


def drop(name, w):
    """A cube released overlapping a resting cube (centres 0.15 and 0.1 apart, side 0.2) or a robot
    (centre 0.2 from a robot's, contact at 0.26): how far each cube ends up from where it was, 2 s later,
    and a cube dropped 0.3 ahead of its carrier that keeps driving at full speed for 0.5 s, then stops."""
    out = {}
    for gap in (0.15, 0.10):
        b, _ = _world(name, [[-3.0, -3.0, 0.0]], [[0.0, 0.0, 0.0], [2.0, 2.0, 0.0]])
        b.set_cube_poses(np.array([[0.0, 0.0, 0.0], [-3.0 + 0.0, -3.0 + 0.0, 0.0]]))
        assert b.grasp(0, 1)
        b.release(0, np.array([gap, 0.0, 0.0]))
        _run(b, [[0.0, 0.0]], 100)
        c = b.cube_poses()
        out[f"cube_overlap{gap}_moved"] = float(np.hypot(c[1, 0] - gap, c[1, 1]))
        out[f"cube_overlap{gap}_other"] = float(np.hypot(c[0, 0], c[0, 1]))
    b, _ = _world(name, [[0.0, 0.0, 0.0], [-3.0, -3.0, 0.0]], [[-3.0, -3.0, 0.0]])
    assert b.grasp(1, 0)
    b.release(1, np.array([0.2, 0.0, 0.0]))
    _run(b, [[0.0, 0.0], [0.0, 0.0]], 100)
    c, r = b.cube_poses()[0], b.robot_poses()[0]
    out["cube_in_robot_moved"] = float(np.hypot(c[0] - 0.2, c[1]))
    out["robot_moved"] = float(np.hypot(r[0], r[1]))
    b, _ = _world(name, [[0.0, 0.0, 0.0]], [[0.3, 0.0, 0.0]])
    assert b.grasp(0, 0)
    _run(b, [[w, w]], 25)
    x0 = b.robot_poses()[0, 0]
    b.release(0, np.array([x0 + 0.3, 0.0, 0.0]))
    _run(b, [[w, w]], 25)
    _run(b, [[0.0, 0.0]], 100)
    out["drop_then_drive_cube_dx"] = float(b.cube_poses()[0, 0] - (x0 + 0.3))
    return out


def robot(name, w):
    b, _ = _world(name, [[-2.0, 0.0, 0.0], [-1.62, 0.0, 0.0]])
    _run(b, [[w, w], [0.0, 0.0]], 25)
    p0 = b.robot_poses().copy()
    _run(b, [[w, w], [0.0, 0.0]], 50)
    p1 = b.robot_poses().copy()
    return {"pusher_v": p1[0, 0] - p0[0, 0], "pushed_v": p1[1, 0] - p0[1, 0],
            "gap": p1[1, 0] - p1[0, 0] - 0.32}


def spinup(name, w):
    """Forward speed per 0.02 s step from rest at wheel speed ``w`` (steps 1-6), and the time from full
    speed forward to 90 % of it backward (docs/world.md, "Wheel acceleration")."""
    b, spec = _world(name, [[0.0, 0.0, 0.0]])
    out, prev = {}, b.robot_poses()[0].copy()
    for t in range(40):
        b.set_wheel_speeds(np.array([[w, w] if t < 15 else [-w, -w]], dtype=float))
        b.step()
        p = b.robot_poses()[0].copy()
        v = ((p[0] - prev[0]) * math.cos(prev[2]) + (p[1] - prev[1]) * math.sin(prev[2])) / DT
        prev = p
        if t < 6:
            out[f"v_step{t + 1}"] = v
        elif t >= 15 and "reverse_s" not in out and v <= -0.9 * spec.wheel_radius * w:
            out["reverse_s"] = (t - 14) * DT
    out.setdefault("reverse_s", math.nan)
    return out


def grasp(name, _w):
    lo, hi = 0.2, 1.0
    for _ in range(20):
        mid = 0.5 * (lo + hi)
        b, _ = _world(name, [[0.0, 0.0, 0.0]], [[mid, 0.0, 0.0]])
        if b.grasp(0, 0):
            lo = mid
        else:
            hi = mid
    return {"reach": lo}


PROBES_ALL = {"free": free, "push": push, "push_off": lambda n, w: push(n, w, 0.1), "wall": wall,
          "wall_angles": wall_angles, "glance": glance, "headon": headon, "drop": drop,
          "robot": robot, "spinup": spinup, "grasp": grasp}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--backends", default="numba2d,pymunk2d,pybullet3d")
    ap.add_argument("--wheel", type=float, default=15.0, help="wheel speed, rad/s")
    ap.add_argument("--probes", default=",".join(PROBES_ALL))
    args = ap.parse_args()
    PROBES = {k: PROBES_ALL[k] for k in args.probes.split(",")}
    names = args.backends.split(",")
    for probe, fn in PROBES.items():
        res = {n: fn(n, args.wheel) for n in names}
        keys = list(res[names[0]])
        print(f"\n[{probe}] wheel {args.wheel} rad/s")
        print(f"{'':<22}" + "".join(f"{n:>14}" for n in names))
        for k in keys:
            print(f"{k:<22}" + "".join(f"{res[n][k]:>14.4f}" for n in names))


if __name__ == "__main__":
    main()
