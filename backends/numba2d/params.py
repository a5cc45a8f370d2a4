"""numba2d's parameter array (indices ``P_*``, :func:`make_params`) and the solver's fixed constants.

Every kernel of :mod:`backends.numba2d` takes the ``(NUM_PARAMS,)`` float64 array :func:`make_params`
builds; the model behind each entry is in the package docstring and docs/numba2d.md.
"""

from __future__ import annotations

import numpy as np

from backends.base import FloatArray, RobotSpec

P_DT = 0             #: physics step, s
P_WHEEL_RADIUS = 1   #: wheel radius r, units
P_WHEEL_SEP = 2      #: wheel separation b, units
P_MAX_WHEEL = 3      #: wheel speed limit, rad/s
P_ROBOT_RADIUS = 4   #: robot disc radius, units
P_ROBOT_MASS = 5     #: robot mass, kg
P_CUBE_HALF = 6      #: cube half side, units
P_CUBE_MASS = 7      #: cube mass, kg
P_MU = 8             #: cube floor friction coefficient
P_GRAVITY = 9        #: floor-normal gravity, units/s^2 (friction limits only)
P_SUBSTEPS = 10      #: sub-steps per step (a whole number)
P_ITERATIONS = 11    #: most projection sweeps per sub-step (a whole number)
P_MARGIN = 12        #: broad-phase growth of the bounding boxes, units
P_REACH = 13         #: grasp reach (centre to centre), units
P_SPIN_CAP = 14      #: largest cube turn rate a sub-step's contacts leave, rad/s
P_CONTACT_MU = 15    #: Coulomb friction between touching shapes (all contacts)
P_COLLISION_BIAS = 16  #: fraction of an overlap found at a sub-step's start left after 1 s (Chipmunk's)
P_SLOP = 17          #: overlap (units) an overlap found at a sub-step's start is corrected down to
P_ROBOT_HOLD = 18    #: share of a robot-robot correction a robot's motors hold back when it is not driving in
NUM_PARAMS = 19

#: wall candidates take bodies within this many broad-phase margins: a body pushed through a crowd
#: during the sweeps must not reach a wall it was not paired with (1 margin let a robot 0.016 in)
WALL_MARGIN = 4.0
#: most corrections of one cube against one wall per sweep (each re-measures the contact)
WALL_REPEATS = 4
#: below this half turn per sub-step (rad), sinc(x) = 1 - x^2 / 6 (error < 1e-17)
SINC = 1e-4


def make_params(dt: float = 0.02, spec: RobotSpec | None = None, cube_side: float = 0.2,
                cube_mass: float = 0.1, cube_friction: float = 0.5, gravity: float = 9.81,
                substeps: int = 1, iterations: int = 4, margin: float = 0.02,
                spin_cap: float = 1.0, contact_friction: float = 0.2, collision_bias: float = 1e-30,
                collision_slop: float = 1e-3, robot_hold: float = 0.0) -> FloatArray:
    """The ``(NUM_PARAMS,)`` parameter array of :func:`step_worlds` (indices ``P_*``).

    ``spin_cap``: the cube turn-rate cap in units of ``v_max / half_side`` (a cube's edge moving at the
    robots' top speed ``r w_max``). ``collision_bias`` and ``collision_slop``: an overlap a pair already
    had at a sub-step's start (a drop onto a body, a teleport) is position error, not momentum: each
    sub-step of ``h`` corrects the fraction ``1 - collision_bias^h`` of its depth beyond
    ``collision_slop``, and that correction is kept out of the velocities (Chipmunk's bias velocity; the
    defaults are pymunk2d's settings); see docs/numba2d.md. ``robot_hold`` in ``[0, 1)``: motors that
    hold against a push (docs/numba2d.md section 1, "Motors that hold"): in a robot-robot contact a robot
    whose own motion of the sub-step is not into the contact weighs ``1 - robot_hold`` against the other's
    1 in the split of the correction; 0 (the default) is the equal split of two free discs.
    """
    spec = spec or RobotSpec()
    p = np.zeros(NUM_PARAMS)
    p[P_DT] = dt
    p[P_WHEEL_RADIUS] = spec.wheel_radius
    p[P_WHEEL_SEP] = spec.wheel_separation
    p[P_MAX_WHEEL] = spec.max_wheel_speed_rad_s
    p[P_ROBOT_RADIUS] = spec.radius
    p[P_ROBOT_MASS] = spec.mass
    p[P_CUBE_HALF] = 0.5 * cube_side
    p[P_CUBE_MASS] = cube_mass
    p[P_MU] = cube_friction
    p[P_GRAVITY] = gravity
    p[P_SUBSTEPS] = int(substeps)
    p[P_ITERATIONS] = int(iterations)
    p[P_MARGIN] = margin
    p[P_REACH] = spec.grasp_reach
    p[P_SPIN_CAP] = spin_cap * spec.wheel_radius * spec.max_wheel_speed_rad_s / (0.5 * cube_side)
    p[P_CONTACT_MU] = contact_friction
    p[P_COLLISION_BIAS] = collision_bias
    p[P_SLOP] = collision_slop
    p[P_ROBOT_HOLD] = robot_hold
    return p
