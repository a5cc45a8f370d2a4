"""numba 2D world: B worlds of differential-drive discs, sliding square cubes and capsule walls, one call.

The same bodies and semantics as :mod:`backends.pymunk2d` (``drive="velocity"``), written as plain
``@njit`` functions over arrays with a leading world axis, so that one call steps ``B`` worlds and a
whole-episode numba kernel can call the step itself. The model (docs/numba2d.md):

* **Robots** are discs of ``robot_radius`` and mass ``robot_mass``. Each sub-step of ``h = dt / substeps``
  a robot moves along the exact unicycle arc of its commanded ``v = r (w_r + w_l) / 2``,
  ``omega = r (w_r - w_l) / b`` (wheel speeds clipped to ``+-max_wheel``; the arc of
  :func:`backends.kinematic.unicycle_step`), then contacts push it. Arcs at constant ``v, omega`` compose,
  so a robot that touches nothing lands on the kinematic reference whatever ``substeps`` is. The command
  is re-applied every sub-step (a robot pushed aside does not keep the push as velocity), as pymunk2d
  re-sets the chord velocity every step.
* **Cubes** are squares of half side ``cube_half`` and mass ``cube_mass`` with velocity
  ``[vx, vy, omega]``. Each sub-step Coulomb floor friction removes at most ``mu g h`` from the speed
  ``|(vx, vy)|`` and at most ``(mu g / cube_half) h`` from ``|omega|`` (force limit ``mu m g`` and torque
  limit ``mu m g side / 3`` over the square's moment ``m side^2 / 6``: pymunk2d's friction joints), then
  the cube moves ``x += v h``, ``theta += omega h``. A cube given speed ``v0`` stops after
  ``h sum_k (v0 - k mu g h) -> v0^2 / (2 mu g)``.
* **Walls** are static capsules ``[x0, y0, x1, y1, radius]``.
* **Contacts** (robot-robot, robot-cube, cube-cube, robot-wall, cube-wall) are resolved by projection
  (position-based dynamics, Gauss-Seidel): after the sub-step's motion, each overlapping pair is moved
  apart along its contact normal by the overlap, shared by inverse mass (with the cube's rotation through
  ``(r x n)^2 / I`` at the contact point, ``I = m side^2 / 6``); walls are infinitely heavy and come last
  in each sweep, so no body ends a sweep inside a wall it touches. Up to ``iterations`` sweeps, stopping
  early when a sweep moves nothing (a cube is corrected against a wall up to 4 times per sweep: its
  rotation's share is linearised). A cube's velocity is then its displacement over the sub-step
  (contacts are inelastic), its turn rate capped at ``spin_cap * v_max / cube_half``. After each
  contact's normal correction, Coulomb contact friction (``contact_friction``, 0.2: calibrated to
  pymunk2d's 0.3) undoes the contact points' tangential slip up to ``mu`` times the correction, turning
  robots through their disc moment ``m R^2 / 2`` as pymunk2d's friction does. Pairs come from a
  sort-and-sweep broad phase on x (bounding boxes grown by ``margin``), so the pair loops grow with the
  number of neighbours, not ``N^2``.
* **Grasp / release** (the Backend contract): a carried cube sits at its carrier's pose, takes no part in
  contacts or friction, and is invisible to rays (``holder >= 0``); release puts it at a pose, at rest.

Compiled interface
------------------
State (``B`` worlds, ``N`` robots and ``M`` cubes per world, ``W`` walls shared; config units, s, rad,
kg; theta wrapped to (-pi, pi] after every step)::

    robots   (B, N, 3) float64  robot poses [x, y, theta]                       (in/out)
    cubes    (B, M, 3) float64  cube poses [x, y, theta]; carried: the carrier's (in/out)
    cube_vel (B, M, 3) float64  cube velocities [vx, vy, omega], units/s, rad/s (in/out)
    carried  (B, N)    int64    cube carried by each robot, -1 none             (in/out)
    holder   (B, M)    int64    robot carrying each cube, -1 none (the inverse) (in/out)
    wheels   (B, N, 2) float64  wheel speeds [right, left], rad/s               (in)
    walls    (W, 5)    float64  capsules [x0, y0, x1, y1, radius]               (in)
    params   (NUM_PARAMS,) float64, from make_params(); indices P_* below        (in)

Functions (all ``@njit(cache=True)``, callable from other numba code)::

    step_worlds(robots, cubes, cube_vel, carried, holder, wheels, walls, params) -> None
        advance every world by params[P_DT] seconds, in place.
    grasp_world(robots, cubes, cube_vel, carried, holder, params, b, robot, cube) -> bool
        in world b: attach cube to robot if both are free and |cube - robot| <= params[P_REACH].
    release_world(robots, cubes, cube_vel, carried, holder, b, robot, x, y, theta) -> None
        in world b: put the cube robot carries (if any) at [x, y, theta], at rest.
    sync_carried(robots, cubes, carried) -> None
        carried cubes to their carriers' poses (step_worlds and grasp_world do it themselves).

``step_worlds_ref`` is the plain-numpy twin of ``step_worlds`` (tests bind them bit for bit, per step).
One world of it is :class:`Numba2DBackend` (registry name ``numba2d``); :meth:`Numba2DBackend.join_batch`
binds ``B`` of them to shared arrays so that :class:`swarm2d.batch.WorldBatch` steps all with one call.

Modules: :mod:`~backends.numba2d.params` (``P_*``, :func:`make_params`), :mod:`~backends.numba2d.contacts`
(narrow phase), :mod:`~backends.numba2d.solver` (broad phase, projection with bias, contact friction),
:mod:`~backends.numba2d.step` (the compiled interface above), :mod:`~backends.numba2d.twin` (the numpy
twin), :mod:`~backends.numba2d.backend` (the Backend classes). The names below are the package's public
interface.
"""

from __future__ import annotations

from backends.numba2d.backend import Numba2DBackend, Numba2DWorlds
from backends.numba2d.contacts import box_box, box_capsule, disc_box, disc_capsule, disc_disc
from backends.numba2d.params import (
    NUM_PARAMS,
    P_COLLISION_BIAS,
    P_CONTACT_MU,
    P_CUBE_HALF,
    P_CUBE_MASS,
    P_DT,
    P_GRAVITY,
    P_ITERATIONS,
    P_MARGIN,
    P_MAX_WHEEL,
    P_MU,
    P_REACH,
    P_ROBOT_HOLD,
    P_ROBOT_MASS,
    P_ROBOT_RADIUS,
    P_SLOP,
    P_SPIN_CAP,
    P_SUBSTEPS,
    P_WHEEL_RADIUS,
    P_WHEEL_SEP,
    make_params,
)
from backends.numba2d.step import grasp_world, release_world, step_worlds, sync_carried
from backends.numba2d.twin import step_worlds_ref

__all__ = ["Numba2DBackend", "Numba2DWorlds", "step_worlds", "step_worlds_ref", "grasp_world",
           "release_world", "sync_carried", "make_params", "disc_disc", "disc_box", "box_box",
           "disc_capsule", "box_capsule", "NUM_PARAMS", "P_DT", "P_WHEEL_RADIUS", "P_WHEEL_SEP",
           "P_MAX_WHEEL",
           "P_ROBOT_RADIUS", "P_ROBOT_MASS", "P_CUBE_HALF", "P_CUBE_MASS", "P_MU", "P_GRAVITY", "P_SUBSTEPS",
           "P_ITERATIONS", "P_MARGIN", "P_REACH", "P_SPIN_CAP", "P_CONTACT_MU", "P_COLLISION_BIAS", "P_SLOP",
           "P_ROBOT_HOLD"]
