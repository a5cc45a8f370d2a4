"""Conformance suite every physics backend passes (docs/model.md section 10).

``check_backend(factory)`` builds fresh backends with ``factory()`` and runs each named check below; each
check is also a public function, so a test can show that it catches the breakage it is meant to catch.
Checks build their own worlds in the 10 x 10 arena (walls at +-5, :func:`backends.base.arena_walls`) with
the default :class:`backends.base.RobotSpec` (radius 0.16, wheel radius 0.077, separation 0.24, 15 rad/s).

=============================  ==========================================================================
check                          property
=============================  ==========================================================================
``check_drive_straight``       10 s at equal wheel speeds lands within 1 % of ``start + v T (cos, sin)``
``check_spin_in_place``        ``w_r = -w_l`` turns at ``omega = r (w_r - w_l) / b`` within 2 %, in place
``check_rays_analytic``        rays against a wall, a robot disc, cube faces and corners, a miss,
                               ``ignore_robot``: fractions, kinds and indices equal the analytic answers
``check_ray_inside``           a ray starting inside a robot, a cube (or a thick wall) hits it at 0
``check_grasp``                grasp within / beyond reach, one carrier per cube, one cube per robot, the
                               carried cube follows its robot and is invisible to rays, release puts it
                               at the pose and it stays there
``check_determinism``          two fresh instances, same commands (with collisions) -> identical state
``check_no_escape``            30 robots, random full-speed commands, 10^5 steps: nobody leaves the arena
``check_agrees_with_kinematic``  robots that touch nothing follow ``backends.kinematic`` exactly
``check_capabilities``         the class's declared capabilities (:class:`backends.base.Backend`) are
                               true: declared iff overridden, and each gives the contract's numbers
=============================  ==========================================================================

Every check returns a dict of measured errors and raises ``AssertionError`` naming itself and the numbers.
Theta must be wrapped to (-pi, pi] in every pose any check reads.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from backends import rays
from backends.base import CAPABILITIES, CAPABILITY_MEMBERS, Backend, BodyKind, RobotSpec, arena_walls
from backends.geometry import ray_shapes_ref
from backends.kinematic import KinematicBackend

Factory = Callable[[], Backend]

ARENA = 10.0  #: arena side, config units (walls at +-ARENA/2)
CUBE_SIDE = 0.2
CUBE_MASS = 0.1


class BackendCheckError(AssertionError):
    """A conformance check failed; ``check`` names it, ``measured`` holds its numbers."""

    def __init__(self, check: str, message: str, measured: dict | None = None):
        self.check = check
        self.measured = dict(measured or {})
        super().__init__(f"{check}: {message}")


def _fail(check: str, message: str, measured: dict | None = None) -> None:
    raise BackendCheckError(check, message, measured)


def _poses(backend: Backend, check: str) -> np.ndarray:
    """``robot_poses()`` after checking shape, finiteness and theta in (-pi, pi]."""
    p = np.asarray(backend.robot_poses(), dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3:
        _fail(check, f"robot_poses() has shape {p.shape}, expected (N, 3)")
    if not np.all(np.isfinite(p)):
        _fail(check, "robot_poses() contains non-finite values")
    th = p[:, 2]
    if np.any(th <= -np.pi) or np.any(th > np.pi):
        _fail(check, f"theta not wrapped to (-pi, pi]: min {th.min():.6g}, max {th.max():.6g}")
    return p


def _angle_diff(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.abs(np.mod(np.asarray(a) - np.asarray(b) + np.pi, 2 * np.pi) - np.pi)


def _world(factory: Factory, robots, cubes=None, walls: bool = True, spec: RobotSpec | None = None):
    backend = factory()
    backend.add_robots(spec or RobotSpec(), np.asarray(robots, dtype=np.float64).reshape(-1, 3))
    if cubes is not None and len(cubes):
        backend.add_cubes(CUBE_SIDE, CUBE_MASS, np.asarray(cubes, dtype=np.float64).reshape(-1, 3))
    if walls:
        backend.add_walls(arena_walls(ARENA, ARENA))
    return backend


def _steps(backend: Backend, seconds: float) -> int:
    return int(round(seconds / backend.dt))


# -- checks ----------------------------------------------------------------------------------------
def check_drive_straight(factory: Factory, tol: float = 0.01, seconds: float = 10.0,
                         wheel_speed: float = 8.0) -> dict:
    """Two robots at equal wheel speeds for ``seconds`` land within ``tol`` (relative) of the line's end.

    Analytic end point: ``start + v T (cos theta, sin theta)``, ``v = r w``; the error is divided by the
    distance travelled ``v T`` (8 rad/s, 10 s: 6.16 units, so the robots stay clear of the walls).
    """
    name = "check_drive_straight"
    start = np.array([[-3.0, -3.0, np.pi / 4], [3.5, -3.5, np.pi / 2]])
    backend = _world(factory, start)
    spec = backend.spec
    backend.set_wheel_speeds(np.full((2, 2), wheel_speed))
    n = _steps(backend, seconds)
    for _ in range(n):
        backend.step()
    p = _poses(backend, name)
    dist = spec.wheel_radius * wheel_speed * n * backend.dt
    expect = start[:, :2] + dist * np.column_stack([np.cos(start[:, 2]), np.sin(start[:, 2])])
    rel = float(np.max(np.hypot(*(p[:, :2] - expect).T)) / dist)
    heading = float(np.max(_angle_diff(p[:, 2], start[:, 2])))
    out = {"relative_position_error": rel, "heading_error_rad": heading}
    if not rel <= tol:
        _fail(name, f"end point off by {rel:.4%} of the {dist:.3f} units travelled (allowed {tol:.2%}); "
                    f"got {p[:, :2].tolist()}, expected {expect.tolist()}", out)
    if not heading <= tol:
        _fail(name, f"heading drifted by {heading:.4g} rad driving straight (allowed {tol})", out)
    return out


def check_spin_in_place(factory: Factory, tol: float = 0.02, seconds: float = 2.0,
                        wheel_speed: float = 6.0) -> dict:
    """``w_r = +w, w_l = -w`` turns counter-clockwise at ``omega = 2 r w / b`` within ``tol``, in place."""
    name = "check_spin_in_place"
    start = np.array([[0.0, 0.0, 0.3], [2.0, 1.0, -2.0]])
    backend = _world(factory, start)
    spec = backend.spec
    w = np.array([[wheel_speed, -wheel_speed], [-0.5 * wheel_speed, 0.5 * wheel_speed]])
    backend.set_wheel_speeds(w)
    expect = spec.wheel_radius * (w[:, 0] - w[:, 1]) / spec.wheel_separation
    n = _steps(backend, seconds)
    prev = start[:, 2].copy()
    total = np.zeros(2)
    drift = 0.0
    for _ in range(n):
        backend.step()
        p = _poses(backend, name)
        total += np.mod(p[:, 2] - prev + np.pi, 2 * np.pi) - np.pi  # unwrap (|omega dt| < pi)
        prev = p[:, 2]
        drift = max(drift, float(np.max(np.hypot(*(p[:, :2] - start[:, :2]).T))))
    measured = total / (n * backend.dt)
    rel = float(np.max(np.abs(measured - expect) / np.abs(expect)))
    out = {"relative_omega_error": rel, "max_drift": drift}
    if not rel <= tol:
        _fail(name, f"turn rate {measured.tolist()} rad/s, expected {expect.tolist()} "
                    f"(relative error {rel:.4%}, allowed {tol:.2%})", out)
    if not drift <= 0.02:
        _fail(name, f"spinning robot drifted {drift:.4g} units from its spot (allowed 0.02)", out)
    return out


def _ray_scene(factory: Factory):
    robots = [[0.0, 0.0, 0.0], [2.0, 0.0, 0.7]]
    cubes = [[0.0, 2.0, 0.0], [-2.0, 2.0, np.pi / 4]]
    return _world(factory, robots, cubes)


def check_rays_analytic(factory: Factory, tol: float = 1e-9) -> dict:
    """First hits of hand-placed rays equal their closed-form fractions, kinds and indices.

    Walls are capsules of ``backend.wall_radius`` (:class:`backends.base.Backend`) around the segments
    at +-5.
    """
    name = "check_rays_analytic"
    backend = _ray_scene(factory)
    r = backend.spec.radius
    w = float(backend.wall_radius)
    h = 0.5 * CUBE_SIDE
    wall, robot, cube, none = BodyKind.WALL, BodyKind.ROBOT, BodyKind.CUBE, BodyKind.NONE
    # (label, start, end, ignore, fraction, kind, index)
    cases = [
        ("bottom wall", (-1, -3), (-1, -7), -1, (2 - w) / 4, wall, 0),
        ("right wall", (3.5, 1), (7, 1), -1, (1.5 - w) / 3.5, wall, 1),
        ("top wall", (1, 3), (1, 7), -1, (2 - w) / 4, wall, 2),
        ("robot disc, centre", (2, -1.5), (2, 0), -1, (1.5 - r) / 1.5, robot, 1),
        ("robot disc, off-centre", (2.1, -1.5), (2.1, 0), -1, (1.5 - math.sqrt(r * r - 0.01)) / 1.5, robot,
         1),
        ("cube face", (-1, 2.05), (1, 2.05), -1, (1 - h) / 2, cube, 0),
        ("rotated cube corner", (-3, 2), (-1, 2), -1, (1 - h * math.sqrt(2)) / 2, cube, 1),
        ("miss", (-1, -1), (-1, 1), -1, 1.0, none, -1),
        ("own body ignored", (0, 0), (3, 0), 0, (2 - r) / 3, robot, 1),
    ]
    start = np.array([c[1] for c in cases], dtype=np.float64)
    end = np.array([c[2] for c in cases], dtype=np.float64)
    ignore = np.array([c[3] for c in cases], dtype=np.int64)
    hits = backend.cast_rays(start, end, ignore)
    frac = np.asarray(hits.fraction, dtype=np.float64)
    worst = 0.0
    for k, (label, _s, _e, _i, f, kind, index) in enumerate(cases):
        err = abs(frac[k] - f)
        worst = max(worst, err)
        got = (float(frac[k]), int(hits.kind[k]), int(hits.index[k]))
        if int(hits.kind[k]) != int(kind) or int(hits.index[k]) != index or not err <= tol:
            _fail(name, f"ray '{label}' {start[k].tolist()} -> {end[k].tolist()}: got (fraction, kind, "
                        f"index) = {got}, expected ({f:.12g}, {int(kind)}, {index}); "
                        f"|fraction error| = {err:.3g} (allowed {tol:g})", {"max_fraction_error": float(err)})
    return {"max_fraction_error": float(worst)}


def check_ray_inside(factory: Factory) -> dict:
    """A ray whose start lies inside a robot, a cube or (if walls are thick) a wall hits it at 0."""
    name = "check_ray_inside"
    backend = _ray_scene(factory)
    w = float(backend.wall_radius)
    cases = [("inside robot 0", (0.05, 0.0), (1.0, 1.0), BodyKind.ROBOT, 0),
             ("inside robot 1, pointing out", (2.1, 0.05), (2.1, -3.0), BodyKind.ROBOT, 1),
             ("inside cube 0", (0.02, 2.01), (0.5, 2.5), BodyKind.CUBE, 0)]
    if w > 0:
        cases.append(("inside the bottom wall", (0.0, -5.0 + 0.5 * w), (0.0, -4.0), BodyKind.WALL, 0))
    hits = backend.cast_rays(np.array([c[1] for c in cases]), np.array([c[2] for c in cases]))
    for k, (label, s, e, kind, index) in enumerate(cases):
        got = (float(hits.fraction[k]), int(hits.kind[k]), int(hits.index[k]))
        if got != (0.0, int(kind), index):
            _fail(name, f"ray '{label}' {s} -> {e}: got (fraction, kind, index) = {got}, "
                        f"expected (0.0, {int(kind)}, {index})")
    return {"rays": len(cases)}


def check_grasp(factory: Factory, tol: float = 1e-9) -> dict:
    """Grasp within and beyond reach, exclusivity, carrying, invisibility to rays, release at a pose."""
    name = "check_grasp"
    # robot 1 is within reach of cube 0 both where it lies and at its carrier's pose
    robots = [[0.0, 0.0, np.pi / 2], [0.38, 0.2, 0.0]]
    cubes = [[0.0, 0.3, 0.0], [1.5, 0.0, 0.0], [0.0, -0.35, 0.0]]
    backend = _world(factory, robots, cubes)
    reach = backend.spec.grasp_reach

    def expect(cond: bool, what: str, measured: dict | None = None) -> None:
        if not cond:
            _fail(name, what, measured)

    carried = np.asarray(backend.carried())
    expect(carried.tolist() == [-1, -1],
           f"carried() before any grasp is {carried.tolist()}, expected [-1, -1]")
    expect(backend.grasp(0, 1) is False,
           f"grasp(0, 1) succeeded at distance 1.5 > grasp_reach {reach} (reach ignored)")
    expect(backend.grasp(0, 0) is True, f"grasp(0, 0) failed at distance 0.3 <= grasp_reach {reach}")
    expect(np.asarray(backend.carried()).tolist() == [0, -1],
           f"after grasp(0, 0) carried() is {np.asarray(backend.carried()).tolist()}, expected [0, -1]")
    expect(backend.grasp(1, 0) is False, "grasp(1, 0) took cube 0 although robot 0 already carries it")
    expect(backend.grasp(0, 2) is False, "grasp(0, 2) gave robot 0 a second cube while it carries cube 0")
    backend.set_wheel_speeds(np.array([[10.0, 8.0], [0.0, 0.0]]))
    follow = 0.0
    for _ in range(50):
        backend.step()
        p = _poses(backend, name)
        c = np.asarray(backend.cube_poses())
        follow = max(follow, float(np.hypot(*(c[0, :2] - p[0, :2]))))
    moved = float(np.hypot(*p[0, :2]))
    expect(moved > 0.5, f"robot 0 moved only {moved:.3g} units in 1 s carrying a cube (expected ~0.7)")
    expect(follow <= tol, f"carried cube lagged its robot by {follow:.3g} units (allowed {tol:g})",
           {"follow_error": follow})
    # a ray across the carrier's centre (own body ignored) must not see the carried cube
    hits = backend.cast_rays(p[None, 0, :2] - [[0.5, 0.0]], p[None, 0, :2] + [[0.5, 0.0]], np.array([0]))
    expect(int(hits.kind[0]) != BodyKind.CUBE or int(hits.index[0]) != 0,
           "a ray through the carrier hit the carried cube (carried cubes are invisible to rays)")
    th = p[0, 2]
    pose = np.array([p[0, 0] + 0.3 * math.cos(th), p[0, 1] + 0.3 * math.sin(th), th])
    backend.set_wheel_speeds(np.zeros((2, 2)))
    backend.release(0, pose)
    expect(np.asarray(backend.carried()).tolist() == [-1, -1],
           f"after release(0) carried() is {np.asarray(backend.carried()).tolist()}, expected [-1, -1]")
    placed = float(np.max(np.abs(np.asarray(backend.cube_poses())[0] - pose)))
    expect(placed <= tol, f"released cube at {np.asarray(backend.cube_poses())[0].tolist()}, "
                          f"expected {pose.tolist()} (error {placed:.3g})", {"release_error": placed})
    normal = np.array([-math.sin(th), math.cos(th)])
    hits = backend.cast_rays(pose[None, :2] + 0.5 * normal, pose[None, :2])
    got = (float(hits.fraction[0]), int(hits.kind[0]), int(hits.index[0]))
    expect(got[1:] == (int(BodyKind.CUBE), 0) and abs(got[0] - 0.8) <= 1e-6,
           f"a ray at the released cube's face got {got}, expected (0.8, CUBE, 0)")
    for _ in range(25):
        backend.step()
    rest = float(np.max(np.abs(np.asarray(backend.cube_poses())[0, :2] - pose[:2])))
    expect(rest <= 1e-6, f"released cube moved {rest:.3g} units while nothing touched it", {"rest": rest})
    return {"follow_error": follow, "release_error": placed, "rest_drift": rest}


def _random_commands(rng: np.random.Generator, n: int, limit: float) -> np.ndarray:
    """Full-speed-heavy commands ``(n, 2)``: 60 % full ahead, otherwise each wheel +-limit at random."""
    ahead = rng.random(n) < 0.6
    cmd = rng.choice([-limit, limit], size=(n, 2))
    cmd[ahead] = limit
    return cmd


def _grid(n: int, half: float) -> np.ndarray:
    side = int(math.ceil(math.sqrt(n)))
    g = np.linspace(-half, half, side)
    return np.array([(x, y) for y in g for x in g][:n])


def check_determinism(factory: Factory, steps: int = 500, seed: int = 7) -> dict:
    """Two fresh instances given the same commands agree exactly (crowded: robots collide, push cubes)."""
    name = "check_determinism"
    rng = np.random.default_rng(seed)
    robots = np.column_stack([_grid(12, 1.2), rng.uniform(-np.pi, np.pi, 12)])
    cubes = np.column_stack([_grid(6, 2.4) + 0.31, rng.uniform(-np.pi, np.pi, 6)])
    worlds = [_world(factory, robots, cubes) for _ in range(2)]
    limit = worlds[0].spec.max_wheel_speed_rad_s
    commands = [_random_commands(rng, 12, limit) for _ in range(steps // 25 + 1)]
    rays_s = rng.uniform(-5, 5, (64, 2))
    rays_e = rng.uniform(-5, 5, (64, 2))
    diff = 0.0
    for t in range(steps):
        for wld in worlds:
            if t % 25 == 0:
                wld.set_wheel_speeds(commands[t // 25])
            if t == steps // 2:
                _grasp_nearest(wld)
            wld.step()
        a, b = (_poses(wld, name) for wld in worlds)
        ca, cb = (np.asarray(wld.cube_poses()) for wld in worlds)
        diff = max(diff, float(np.max(np.abs(a - b))), float(np.max(np.abs(ca - cb))))
        if diff != 0.0:
            _fail(name, f"two fresh instances diverged at step {t + 1}: max |pose difference| {diff:.3g}",
                  {"max_difference": diff})
    ha, hb = (wld.cast_rays(rays_s, rays_e) for wld in worlds)
    if not (np.array_equal(ha.fraction, hb.fraction) and np.array_equal(ha.kind, hb.kind)
            and np.array_equal(ha.index, hb.index)):
        _fail(name, "two identical worlds answered the same rays differently")
    moved = float(np.max(np.hypot(*(worlds[0].robot_poses()[:, :2] - robots[:, :2]).T)))
    if not moved > 0.5:
        _fail(name, f"robots moved at most {moved:.3g} units: the determinism test did not exercise motion")
    if not np.array_equal(worlds[0].carried(), worlds[1].carried()):
        _fail(name, "carried() differs between two identical worlds")
    return {"max_difference": diff}


def check_no_escape(factory: Factory, steps: int = 100_000, n_robots: int = 30, n_cubes: int = 10,
                    tol: float = 0.05, switch_every: int = 50, seed: int = 3) -> dict:
    """No robot (or cube) ever leaves the arena at full speed.

    ``n_robots`` robots on a grid with ``n_cubes`` cubes get random full-speed wheel commands (60 % full
    ahead, else each wheel +-max) from a seeded Generator, changing every ``switch_every`` steps. After
    every step each robot's disc may overlap the wall line (``|x|, |y| = 5``) by at most ``tol``; cube
    centres may pass ``5 - side / 2`` by at most ``tol``.
    """
    name = "check_no_escape"
    rng = np.random.default_rng(seed)
    robots = np.column_stack([_grid(n_robots, 4.0), rng.uniform(-np.pi, np.pi, n_robots)])
    cubes = np.column_stack([rng.uniform(-4.0, 4.0, (n_cubes, 2)), rng.uniform(-np.pi, np.pi, n_cubes)])
    backend = _world(factory, robots, cubes)
    radius = backend.spec.radius
    limit = backend.spec.max_wheel_speed_rad_s
    bound = 0.5 * ARENA - radius + tol
    cube_bound = 0.5 * ARENA - 0.5 * CUBE_SIDE + tol
    worst = worst_cube = 0.0
    for t in range(steps):
        if t % switch_every == 0:
            backend.set_wheel_speeds(_random_commands(rng, n_robots, limit))
        backend.step()
        p = _poses(backend, name)
        m = float(np.max(np.abs(p[:, :2])))
        if m > worst:
            worst = m
            if m > bound:
                k = int(np.argmax(np.max(np.abs(p[:, :2]), axis=1)))
                _fail(name, f"robot {k} left the arena at step {t + 1}: at {p[k, :2].tolist()}, beyond "
                            f"{bound:.4g} = 5 - radius + {tol}", {"max_abs_xy": m, "step": t + 1})
        if t % 10 == 9 and n_cubes:
            c = np.asarray(backend.cube_poses())
            mc = float(np.max(np.abs(c[:, :2])))
            worst_cube = max(worst_cube, mc)
            if not mc <= cube_bound:  # also catches NaN
                _fail(name, f"a cube left the arena at step {t + 1}: max |x|, |y| = {mc:.4g} > "
                            f"{cube_bound:.4g}",
                      {"max_abs_cube_xy": mc, "step": t + 1})
    return {"max_abs_xy": worst, "max_wall_overlap": worst - (0.5 * ARENA - radius),
            "max_abs_cube_xy": worst_cube, "steps": steps, "robots": n_robots}


def check_agrees_with_kinematic(factory: Factory, steps: int = 1000, tol: float = 1e-6,
                                switch_every: int = 50, seed: int = 11, settle_steps: int = 0) -> dict:
    """Robots far apart (no walls, nothing to touch) follow :class:`backends.kinematic.KinematicBackend`.

    Three robots 100 units apart get independent uniform random wheel speeds in ``[-max, max]``, changing
    every ``switch_every`` steps; positions must agree within ``tol`` units and headings within ``tol``
    rad at every step.

    ``settle_steps = 0`` (the default, for kinematic and 2D backends) compares cumulatively from the
    start. With ``settle_steps = N > 0`` (dynamic backends whose wheels spin up through friction) the
    reference restarts from the backend's poses ``N`` steps after each command switch and poses are
    compared only from then until the next switch: the check then bounds the steady-state drive (speed,
    turn rate, drift) rather than the sum of the physical spin-up lags. ``N`` must be smaller than
    ``switch_every``.
    """
    name = "check_agrees_with_kinematic"
    rng = np.random.default_rng(seed)
    start = np.array([[-100.0, 0.0, 0.4], [0.0, 0.0, -2.5], [100.0, 0.0, 3.0]])
    backend = _world(factory, start, walls=False)
    reference = KinematicBackend(dt=backend.dt)
    reference.add_robots(RobotSpec(), start)
    limit = backend.spec.max_wheel_speed_rad_s
    settle = int(settle_steps)
    if not 0 <= settle < switch_every:
        raise ValueError(f"settle_steps must lie in [0, switch_every = {switch_every}), got {settle_steps!r}")
    pos_err = ang_err = 0.0
    for t in range(steps):
        if t % switch_every == 0:
            cmd = rng.uniform(-limit, limit, (3, 2))
            backend.set_wheel_speeds(cmd)
            reference.set_wheel_speeds(cmd)
        backend.step()
        reference.step()
        if settle:
            since = t % switch_every + 1          # backend steps since the last switch
            if since < settle:
                continue
            if since == settle:                   # restart the reference from where the backend is
                reference.set_robot_poses(_poses(backend, name))
                reference.set_wheel_speeds(cmd)
                continue
        p, q = _poses(backend, name), reference.robot_poses()
        pos_err = max(pos_err, float(np.max(np.hypot(*(p[:, :2] - q[:, :2]).T))))
        ang_err = max(ang_err, float(np.max(_angle_diff(p[:, 2], q[:, 2]))))
        if not (pos_err <= tol and ang_err <= tol):
            _fail(name, f"diverged from the kinematic reference at step {t + 1}: position error "
                        f"{pos_err:.3g} units, heading error {ang_err:.3g} rad (allowed {tol:g})",
                  {"position_error": pos_err, "heading_error": ang_err, "step": t + 1})
    return {"position_error": pos_err, "heading_error": ang_err}


def _defined_by(cls: type, member: str) -> type | None:
    """The class of ``cls``'s MRO whose ``__dict__`` defines ``member`` (None: none does)."""
    return next((k for k in cls.__mro__ if member in vars(k)), None)


def _capability_scene(factory: Factory):
    rng = np.random.default_rng(11)
    robots = np.column_stack([_grid(6, 1.2), rng.uniform(-np.pi, np.pi, 6)])
    cubes = np.column_stack([_grid(4, 2.4) + 0.31, rng.uniform(-np.pi, np.pi, 4)])
    return robots, cubes, rng


def _grasp_nearest(backend: Backend) -> None:
    """Robot 0 grasps the cube nearest to it (if within reach)."""
    gap = backend.cube_poses()[:, :2] - backend.robot_poses()[0, :2]
    backend.grasp(0, int(np.argmin(np.hypot(gap[:, 0], gap[:, 1]))))


def _state(backend: Backend) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return (np.asarray(backend.robot_poses()), np.asarray(backend.cube_poses()),
            np.asarray(backend.carried()))


def check_capabilities(factory: Factory, steps: int = 60) -> dict:
    """The optional capabilities the backend's class declares (:attr:`backends.base.Backend.capabilities`)
    are true, and it overrides no optional member it does not declare.

    * every name is one of :data:`backends.base.CAPABILITIES`; ``wall_radius`` is a finite float >= 0;
    * ``set_poses``: the same state as ``set_robot_poses`` then ``set_cube_poses``, also ``steps`` steps on;
      and on every backend (declared or not) it starts an episode afresh: a world that has run (a grasp
      included) gives after ``set_poses`` and ``steps`` steps the numbers of a fresh world;
    * ``step_with``: the same numbers, every step, as ``set_wheel_speeds``, ``step`` and the three reads;
    * ``ray_footprints``: undeclared, always None; declared and not None, ``(spec.radius, side / 2, (W, 5)
      segments)`` with :meth:`cast_rays` equal, bit for bit, to the ray kernel on those footprints (a
      carried cube included);
    * ``join_batch``: two joined worlds stepped by one call give the numbers of two worlds stepped alone;
    * ``close``: may be called twice; ``visuals``: :meth:`render_frame` gives an ``(h, w, 3)`` uint8 image.
    """
    name = "check_capabilities"
    robots, cubes, rng = _capability_scene(factory)
    b0 = _world(factory, robots, cubes)
    cls = type(b0)
    caps = cls.capabilities
    if not isinstance(caps, frozenset) or not caps <= CAPABILITIES:
        _fail(name, f"{cls.__name__}.capabilities = {caps!r}: expected a frozenset of names from "
                    f"{sorted(CAPABILITIES)}")
    wr = b0.wall_radius
    if not (isinstance(wr, (float, int)) and math.isfinite(wr) and wr >= 0):
        _fail(name, f"wall_radius = {wr!r}: expected a finite float >= 0")
    for cap, members in CAPABILITY_MEMBERS.items():
        for m in members:
            own = _defined_by(cls, m) is not Backend
            if own != (cap in caps):
                _fail(name, f"{cls.__name__} {'overrides' if own else 'does not override'} {m}() but "
                            f"{'does not declare' if own else 'declares'} the {cap!r} capability")
    limit = b0.spec.max_wheel_speed_rad_s
    commands = [_random_commands(rng, len(robots), limit) for _ in range(steps // 20 + 1)]
    measured: dict = {"capabilities": sorted(caps)}
    worlds = [b0]

    def drive(bs, t):
        a = commands[t // 20]
        if "step_with" in caps:
            out = _state(bs[0])
            out = tuple(x.copy() for x in out)
            bs[0].step_with(a, *out)
            bs[1].set_wheel_speeds(a)
            bs[1].step()
            if not all(np.array_equal(x, y) for x, y in zip(out, _state(bs[1]), strict=True)):
                _fail(name, f"step_with() differs from set_wheel_speeds + step + reads at step {t + 1}")
        else:
            for b in bs:
                b.set_wheel_speeds(a)
                b.step()

    if "set_poses" in caps or "step_with" in caps:
        pair = [_world(factory, robots, cubes) for _ in range(2)]
        worlds += pair
        new_r = robots + np.array([0.2, -0.1, 0.5])
        new_c = cubes + np.array([-0.15, 0.1, 0.3])
        pair[0].set_poses(new_r, new_c)  # the base's default when the capability is not declared
        pair[1].set_robot_poses(new_r)
        pair[1].set_cube_poses(new_c)
        for t in range(steps):
            drive(pair, t)
            if not all(np.array_equal(x, y) for x, y in zip(_state(pair[0]), _state(pair[1]), strict=True)):
                _fail(name, f"set_poses() then {t + 1} steps differs from set_robot_poses + set_cube_poses")
    # any backend: set_poses starts an episode afresh (World.reset calls it): a world that has run (a grasp
    # included) then gives a fresh world's numbers, so no episode depends on the episodes before it
    used, fresh = _world(factory, robots, cubes), _world(factory, robots, cubes)
    worlds += [used, fresh]
    for t in range(2 * steps):
        if t == steps // 3:
            _grasp_nearest(used)
        for b in (used, fresh) if t >= steps else (used,):
            if t == steps:
                b.set_poses(robots + np.array([-0.1, 0.15, -0.4]), cubes)
            b.set_wheel_speeds(commands[(t % steps) // 20])
            b.step()
        if t >= steps and not all(map(np.array_equal, _state(used), _state(fresh))):
            _fail(name, f"set_poses() on a world that has run, then {t + 1 - steps} steps, differs from a "
                        "fresh world's: an episode would depend on the episodes before it")
    fp = b0.ray_footprints()
    if "ray_footprints" not in caps and fp is not None:
        _fail(name, "ray_footprints() returned footprints but the class does not declare the capability")
    if fp is not None:
        r, half, seg = fp
        seg = np.asarray(seg)
        if r != b0.spec.radius or half != 0.5 * CUBE_SIDE or seg.ndim != 2 or seg.shape[1] != 5:
            _fail(name, f"ray_footprints() = ({r}, {half}, segments {seg.shape}): expected "
                        f"({b0.spec.radius}, {0.5 * CUBE_SIDE}, (W, 5))")
        _grasp_nearest(b0)
        start, end = rng.uniform(-5.5, 5.5, (256, 2)), rng.uniform(-5.5, 5.5, (256, 2))
        ignore = rng.integers(-1, len(robots), 256)
        poses, cube_poses, carried = _state(b0)
        holder = np.full(len(cube_poses), -1, dtype=np.int64)
        holder[carried[carried >= 0]] = np.flatnonzero(carried >= 0)
        circles, boxes = np.zeros((len(poses), 3)), np.zeros((len(cube_poses), 4))
        active = np.zeros(len(cube_poses), dtype=np.bool_)
        ray_shapes_ref(poses, r, cube_poses, half, holder, circles, boxes, active)
        want = rays.cast_rays(start, end, circles, boxes, active, seg, ignore)
        got = b0.cast_rays(start, end, ignore)
        if not all(np.array_equal(np.asarray(x), y)
                   for x, y in zip((got.fraction, got.kind, got.index), want, strict=True)):
            _fail(name, "cast_rays() differs from the ray kernel on the declared ray_footprints()")
    if "join_batch" in caps:
        alone = [_world(factory, robots, cubes) for _ in range(2)]
        joined_w = [_world(factory, robots, cubes) for _ in range(2)]
        worlds += alone + joined_w
        joined = cls.join_batch(joined_w)
        out = [np.stack(x) for x in zip(*(_state(b) for b in joined_w), strict=True)]
        for t in range(steps):
            a = commands[t // 20]
            joined.step_with(np.stack([a, -a]), *out)
            for b, s in zip(alone, (a, -a), strict=True):
                b.set_wheel_speeds(s)
                b.step()
            want = [np.stack(x) for x in zip(*(_state(b) for b in alone), strict=True)]
            if not all(np.array_equal(x, y) for x, y in zip(out, want, strict=True)):
                _fail(name, f"join_batch(): the joined worlds differ from the worlds alone at step {t + 1}")
    if "visuals" in caps:
        img = np.asarray(b0.render_frame(32, 24))
        if img.shape != (24, 32, 3) or img.dtype != np.uint8:
            _fail(name, f"render_frame(32, 24) gave {img.shape} {img.dtype}, expected (24, 32, 3) uint8")
    for b in worlds:
        b.close()
        b.close()
    return measured


#: name -> check, in the order :func:`check_backend` runs them.
CHECKS: dict[str, Callable[..., dict]] = {
    "drive_straight": check_drive_straight,
    "spin_in_place": check_spin_in_place,
    "rays_analytic": check_rays_analytic,
    "ray_inside": check_ray_inside,
    "grasp": check_grasp,
    "determinism": check_determinism,
    "no_escape": check_no_escape,
    "agrees_with_kinematic": check_agrees_with_kinematic,
    "capabilities": check_capabilities,
}


def check_backend(factory: Factory, *, straight_tol: float = 0.01, spin_tol: float = 0.02,
                  ray_tol: float = 1e-9, agree_tol: float = 1e-6, escape_tol: float = 0.05,
                  escape_steps: int = 100_000, escape_robots: int = 30, quick: bool = False,
                  agree_settle_steps: int = 0, checks: Sequence[str] | None = None) -> dict[str, dict]:
    """Run the conformance checks on fresh backends from ``factory()``.

    Args:
        factory: returns a new, empty backend each call.
        straight_tol: relative end-point error allowed driving straight (1 %).
        spin_tol: relative turn-rate error allowed spinning in place (2 %).
        ray_tol: absolute fraction error allowed against analytic ray answers.
        agree_tol: position (units) and heading (rad) error allowed against the kinematic reference.
        agree_settle_steps: 0 (default) compares with the kinematic reference cumulatively; ``N > 0``
            restarts the reference from the backend's poses ``N`` steps after each command switch and
            compares only from then on (steady-state agreement for backends with a physical spin-up,
            e.g. pybullet3d).
        escape_tol: overlap of a robot's disc with the wall line allowed (units).
        escape_steps: steps of the no-escape run (10^5 in the real suite).
        escape_robots: robots in the no-escape run.
        quick: shorter runs (5000 escape steps, 200 determinism steps, 300 agreement steps), for tests
            that only need a check to fail.
        checks: names from :data:`CHECKS` to run (default: all).

    Returns:
        ``{check name: dict of measured errors}``.

    Raises:
        AssertionError: listing every failing check with its numbers.
    """
    kwargs = {
        "drive_straight": {"tol": straight_tol},
        "spin_in_place": {"tol": spin_tol},
        "rays_analytic": {"tol": ray_tol},
        "ray_inside": {},
        "grasp": {},
        "determinism": {"steps": 200 if quick else 500},
        "no_escape": {"steps": min(escape_steps, 5000) if quick else escape_steps,
                      "n_robots": escape_robots, "tol": escape_tol},
        "agrees_with_kinematic": {"tol": agree_tol, "steps": 300 if quick else 1000,
                                  "settle_steps": agree_settle_steps},
        "capabilities": {"steps": 30 if quick else 60},
    }
    names = list(CHECKS) if checks is None else list(checks)
    unknown = [n for n in names if n not in CHECKS]
    if unknown:
        raise ValueError(f"unknown checks {unknown}; valid: {', '.join(CHECKS)}")
    report: dict[str, dict] = {}
    failures: list[str] = []
    for n in names:
        try:
            report[n] = CHECKS[n](factory, **kwargs[n])
        except BackendCheckError as exc:
            failures.append(str(exc))
    if failures:
        raise AssertionError(f"check_backend: {len(failures)} of {len(names)} checks failed:\n  "
                             + "\n  ".join(failures))
    return report


__all__ = ["check_backend", "CHECKS", "BackendCheckError", "check_drive_straight", "check_spin_in_place",
           "check_rays_analytic", "check_ray_inside", "check_grasp", "check_determinism", "check_no_escape",
           "check_agrees_with_kinematic", "check_capabilities"]
