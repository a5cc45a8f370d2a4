"""Benchmark problems of the NEAT literature: XOR and pole balancing (cart-pole), problem-independent.

* XOR (Stanley & Miikkulainen 2002, section 4.1): :data:`XOR_X`, :data:`XOR_Y`, :func:`xor_fitness`.
* Pole balancing on a cart (section 4.2): one pole with velocities (Markov) or two poles without
  velocities (non-Markov), with the equations of motion of Wieland (1991) as coded for the NEAT paper:
  gravity ``g = -9.8 m/s^2``, cart mass 1 kg, pole 1 half-length 0.5 m and mass 0.1 kg, pole 2 half-length
  0.05 m and mass 0.01 kg, pole hinge friction ``mu_p = 2e-6``, no cart friction, force ``F`` in
  ``[-10, 10]`` N, 4th-order Runge-Kutta steps of 0.01 s, one network activation per step. The track is
  4.8 m (``|x| <= 2.4``) and a pole falls beyond 36 degrees.

  Equations (``i`` = pole, ``l_i`` half-length, ``m_i`` mass, ``M`` cart mass)::

      F_i  = m_i l_i th_i'^2 sin th_i + 3/4 m_i cos th_i (mu_p th_i' / (m_i l_i) + g sin th_i)
      m~_i = m_i (1 - 3/4 cos^2 th_i)
      x''  = (F + sum_i F_i) / (M + sum_i m~_i)
      th_i'' = -3 / (4 l_i) (x'' cos th_i + g sin th_i + mu_p th_i' / (m_i l_i))

  :func:`cart_derivs` (numba) and :func:`cart_derivs_ref` (numpy) compute them;
  :func:`pole_episode` runs a network on the cart for up to ``max_steps`` steps in one compiled loop
  (:func:`pole_episode_ref` is its numpy twin).

The network of :func:`pole_episode` is the discrete-time recurrent network of
:class:`neuro.networks.RecurrentNetwork` (``u(t) = F(g (W_I x(t) + W_N u(t-1) + b))``, thesis Eq. 2.2
with ``dt = tau``), dense ``W (H, I + H)``; its output neuron ``out`` in ``[0, 1]`` gives the force
``F = 10 (2 u_out - 1)`` N.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from neuro._kernels import activate, activate_ref

XOR_X = np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 0.0], [1.0, 1.0]])
"""``(4, 2)`` XOR inputs."""
XOR_Y = np.array([0.0, 1.0, 1.0, 0.0])
"""``(4,)`` XOR targets."""


def xor_fitness(outputs: np.ndarray) -> tuple[float, bool]:
    """The NEAT paper's XOR fitness ``(4 - sum_p |o_p - y_p|)^2`` and whether every output is on the
    right side of 0.5. ``outputs``: ``(4,)`` network outputs for :data:`XOR_X`."""
    o0, o1, o2, o3 = np.asarray(outputs, dtype=np.float64).reshape(4).tolist()  # plain floats: fast
    err = abs(o0) + abs(o1 - 1.0) + abs(o2 - 1.0) + abs(o3)
    return (4.0 - err) ** 2, (o0 <= 0.5) and (o1 > 0.5) and (o2 > 0.5) and (o3 <= 0.5)


GRAVITY = -9.8
CART_MASS = 1.0
POLE_MASS = (0.1, 0.01)
POLE_HALF_LENGTH = (0.5, 0.05)
MU_P = 0.000002
FORCE_MAG = 10.0
DT = 0.01
TRACK_LIMIT = 2.4
ANGLE_LIMIT = 36.0 * math.pi / 180.0
THETA0 = 0.07
"""Initial angle of pole 1, rad (4.01 degrees; the NEAT paper's start ``[0, 0, 0.07, 0, 0, 0]``)."""
MAX_STEPS = 100_000
"""Steps balanced to count as solved (the NEAT paper's 100,000; one network activation per 0.01 s step)."""


@nb.njit(cache=True, inline="always")
def _pole_terms(th, thd, m, l):
    c = math.cos(th)
    s = math.sin(th)
    ml = m * l
    temp = MU_P * thd / ml
    gs = GRAVITY * s
    fi = ml * thd * thd * s + 0.75 * m * c * (temp + gs)
    mi = m * (1.0 - 0.75 * c * c)
    return c, gs, temp, fi, mi


@nb.njit(cache=True)
def cart_derivs(s, force, n_poles, out):
    """Time derivative of the cart state ``s = [x, x', th1, th1', th2, th2']`` (6,) under ``force`` N,
    with ``n_poles`` (1 or 2) poles (module docstring equations), into ``out (6,)``."""
    c1, gs1, t1, f1, m1 = _pole_terms(s[2], s[3], POLE_MASS[0], POLE_HALF_LENGTH[0])
    fsum = f1
    msum = m1
    c2 = gs2 = t2 = 0.0
    if n_poles == 2:
        c2, gs2, t2, f2, m2 = _pole_terms(s[4], s[5], POLE_MASS[1], POLE_HALF_LENGTH[1])
        fsum += f2
        msum += m2
    xdd = (force + fsum) / (msum + CART_MASS)
    out[0] = s[1]
    out[1] = xdd
    out[2] = s[3]
    out[3] = -0.75 * (xdd * c1 + gs1 + t1) / POLE_HALF_LENGTH[0]
    if n_poles == 2:
        out[4] = s[5]
        out[5] = -0.75 * (xdd * c2 + gs2 + t2) / POLE_HALF_LENGTH[1]
    else:
        out[4] = 0.0
        out[5] = 0.0


def cart_derivs_ref(s, force, n_poles, out):
    """Numpy twin of :func:`cart_derivs`."""
    s = np.asarray(s, dtype=np.float64)
    k = 2 if n_poles == 2 else 1
    th, thd = s[2:2 + 2 * k:2], s[3:3 + 2 * k:2]
    m, l = np.array(POLE_MASS[:k]), np.array(POLE_HALF_LENGTH[:k])
    c, sn = np.cos(th), np.sin(th)
    temp = MU_P * thd / (m * l)
    fi = m * l * thd ** 2 * sn + 0.75 * m * c * (temp + GRAVITY * sn)
    mi = m * (1.0 - 0.75 * c ** 2)
    xdd = (force + fi.sum()) / (mi.sum() + CART_MASS)
    out[:] = 0.0
    out[0], out[1] = s[1], xdd
    out[2:2 + 2 * k:2] = thd
    out[3:3 + 2 * k:2] = -0.75 * (xdd * c + GRAVITY * sn + temp) / l


@nb.njit(cache=True)
def rk4_step(s, force, n_poles, dt, k1, k2, k3, k4, tmp):
    """One classical Runge-Kutta step of :func:`cart_derivs`, in place on ``s (6,)`` (scratch arrays)."""
    cart_derivs(s, force, n_poles, k1)
    for q in range(6):
        tmp[q] = s[q] + 0.5 * dt * k1[q]
    cart_derivs(tmp, force, n_poles, k2)
    for q in range(6):
        tmp[q] = s[q] + 0.5 * dt * k2[q]
    cart_derivs(tmp, force, n_poles, k3)
    for q in range(6):
        tmp[q] = s[q] + dt * k3[q]
    cart_derivs(tmp, force, n_poles, k4)
    for q in range(6):
        s[q] += dt / 6.0 * (k1[q] + 2.0 * k2[q] + 2.0 * k3[q] + k4[q])


def rk4_step_ref(s, force, n_poles, dt):
    """Numpy twin of :func:`rk4_step` (in place on ``s``)."""
    def f(y):
        out = np.zeros(6)
        cart_derivs_ref(y, force, n_poles, out)
        return out
    k1 = f(s)
    k2 = f(s + 0.5 * dt * k1)
    k3 = f(s + 0.5 * dt * k2)
    k4 = f(s + dt * k3)
    s += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


@nb.njit(cache=True)
def _observe(s, n_poles, markov, x):
    """Network inputs: Markov ``[x/4.8, x'/2, th1/0.52, th1'/2 (, th2/0.52, th2'/2)]``, else
    ``[x/4.8, th1/0.52 (, th2/0.52)]`` (the NEAT paper's scaling)."""
    k = 0
    x[k] = s[0] / 4.8
    k += 1
    if markov:
        x[k] = s[1] / 2.0
        k += 1
    for p in range(n_poles):
        x[k] = s[2 + 2 * p] / 0.52
        k += 1
        if markov:
            x[k] = s[3 + 2 * p] / 2.0
            k += 1
    return k


def n_pole_inputs(n_poles: int, markov: bool) -> int:
    """Problem inputs of :func:`pole_episode` (without the bias input)."""
    return (1 + n_poles) * (2 if markov else 1)


@nb.njit(cache=True, error_model="numpy")
def pole_episode(W, gain, bias, act, u0, out, bias_input, n_poles, markov, max_steps, s0):
    """Run a network on the cart from state ``s0`` until a failure or ``max_steps`` steps.

    Args:
        W: ``(H, I + H)`` dense weights ``[W_I | W_N]``.
        gain, bias, act: ``(H,)`` float64 neuron gains, biases, activation codes.
        u0: ``(H,)`` initial activities.
        out: index of the output neuron (force ``10 (2 u - 1)`` N).
        bias_input: the last network input is a constant 1.
        n_poles: 1 or 2. markov: velocities among the inputs.
        max_steps: step limit.
        s0: ``(6,)`` initial state.

    Returns:
        ``(steps, jiggle)``: steps balanced, and the sum over the last 100 steps of
        ``|x| + |x'| + |th1| + |th1'|`` (Gruau et al.'s fitness term; over all steps if fewer).
    """
    H = W.shape[0]
    I = W.shape[1] - H
    s = s0.copy()
    u = u0.copy()
    un = np.empty(H)
    x = np.zeros(I)
    k1 = np.empty(6)
    k2 = np.empty(6)
    k3 = np.empty(6)
    k4 = np.empty(6)
    tmp = np.empty(6)
    ring = np.zeros(100)
    steps = 0
    for t in range(max_steps):
        k = _observe(s, n_poles, markov, x)
        if bias_input:
            x[k] = 1.0
        for i in range(H):
            z = 0.0
            for j in range(I):
                z += W[i, j] * x[j]
            for j in range(H):
                z += W[i, I + j] * u[j]
            un[i] = activate(act[i], gain[i] * (z + bias[i]))
        for i in range(H):
            u[i] = un[i]
        force = FORCE_MAG * (2.0 * u[out] - 1.0)
        rk4_step(s, force, n_poles, DT, k1, k2, k3, k4, tmp)
        ring[t % 100] = abs(s[0]) + abs(s[1]) + abs(s[2]) + abs(s[3])
        if abs(s[0]) > TRACK_LIMIT or abs(s[2]) > ANGLE_LIMIT or (n_poles == 2 and abs(s[4]) > ANGLE_LIMIT):
            break
        steps += 1
    return steps, ring.sum()


def pole_episode_ref(W, gain, bias, act, u0, out, bias_input, n_poles, markov, max_steps, s0):
    """Numpy twin of :func:`pole_episode` (same arguments and results; slow, for tests)."""
    H = W.shape[0]
    I = W.shape[1] - H
    s = np.array(s0, dtype=np.float64)
    u = np.array(u0, dtype=np.float64)
    ring = np.zeros(100)
    steps = 0
    for t in range(max_steps):
        obs = [s[0] / 4.8] + ([s[1] / 2.0] if markov else [])
        for p in range(n_poles):
            obs += [s[2 + 2 * p] / 0.52] + ([s[3 + 2 * p] / 2.0] if markov else [])
        x = np.zeros(I)
        x[:len(obs)] = obs
        if bias_input:
            x[len(obs)] = 1.0
        u = activate_ref(act, gain * (W[:, :I] @ x + W[:, I:] @ u + bias))
        force = FORCE_MAG * (2.0 * u[out] - 1.0)
        rk4_step_ref(s, force, n_poles, DT)
        ring[t % 100] = abs(s[0]) + abs(s[1]) + abs(s[2]) + abs(s[3])
        if abs(s[0]) > TRACK_LIMIT or abs(s[2]) > ANGLE_LIMIT or (n_poles == 2 and abs(s[4]) > ANGLE_LIMIT):
            break
        steps += 1
    return steps, float(ring.sum())


def initial_state(n_poles: int) -> np.ndarray:
    """``(6,)`` the NEAT paper's start: pole 1 at 0.07 rad, everything else 0."""
    return np.array([0.0, 0.0, THETA0, 0.0, 0.0, 0.0])


def gruau_fitness(steps: int, jiggle: float, episode_steps: int = 1000) -> float:
    """Gruau et al. (1996)'s fitness of double pole balancing without velocities (NEAT paper 4.2):
    ``0.1 t / 1000 + 0.9 f2`` with ``f2 = 0`` if ``t < 100`` else ``0.75 / jiggle`` (``jiggle`` the sum of
    ``|x| + |x'| + |th1| + |th1'|`` over the last 100 steps)."""
    f1 = steps / episode_steps
    f2 = 0.0 if steps < 100 else 0.75 / max(jiggle, 1e-12)
    return 0.1 * f1 + 0.9 * f2


def generalization_states(n: int = 5) -> np.ndarray:
    """``(n^4, 6)`` starts of a generalization test in the style of Gruau et al. (625 for ``n = 5``): every
    combination of ``x, x', th1, th1'`` at ``n`` evenly spaced points of [5 %, 95 %] of the ranges +-2.4 m,
    +-1.5 m/s, +-0.2094 rad (12 degrees), +-2.01 rad/s; pole 2 at rest. (Our ranges; the paper's
    test counts a network as general if it balances 1000 steps from at least 200 of the 625.)"""
    q = np.linspace(0.05, 0.95, n)
    xs = q * 4.8 - 2.4
    xds = q * 3.0 - 1.5
    ths = q * 0.4188 - 0.2094
    thds = q * 4.02 - 2.01
    g = np.array(np.meshgrid(xs, xds, ths, thds, indexing="ij")).reshape(4, -1).T
    return np.concatenate([g, np.zeros((g.shape[0], 2))], axis=1)
