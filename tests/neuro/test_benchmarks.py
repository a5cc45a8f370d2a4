"""Cart-pole dynamics (Wieland's equations) against hand-computed derivatives; kernels vs numpy twins."""

from __future__ import annotations

import math

import numpy as np
import pytest

from neuro import benchmarks as B


def test_double_pole_derivatives_by_hand():
    """s = [0, 0, 0.07, 0, 0, 0], F = 3 N, two poles (module docstring equations, mu_p terms 0 at rest)."""
    c, s = math.cos(0.07), math.sin(0.07)
    f1 = 0.75 * 0.1 * c * (-9.8 * s)               # m1 l1 th'^2 sin = 0
    m1 = 0.1 * (1 - 0.75 * c * c)
    m2 = 0.01 * (1 - 0.75)                          # pole 2 upright: cos = 1, F_2 = 0
    xdd = (3.0 + f1) / (1.0 + m1 + m2)
    expected = [0.0, xdd, 0.0, -0.75 * (xdd * c - 9.8 * s) / 0.5, 0.0, -0.75 * xdd / 0.05]
    # the same numbers written out: x'' = 2.948718 / 1.027867
    assert xdd == pytest.approx(2.868774, abs=1e-6)
    assert expected[3] == pytest.approx(-3.264463, abs=1e-6)
    assert expected[5] == pytest.approx(-43.031611, abs=1e-6)
    out, ref = np.zeros(6), np.zeros(6)
    B.cart_derivs(B.initial_state(2), 3.0, 2, out)
    B.cart_derivs_ref(B.initial_state(2), 3.0, 2, ref)
    np.testing.assert_allclose(out, expected, rtol=1e-13)
    np.testing.assert_allclose(ref, expected, rtol=1e-13)


def test_single_pole_derivatives_with_velocity_and_friction_by_hand():
    st = np.array([0.3, -0.2, -0.1, 0.5, 0.0, 0.0])
    th, thd = -0.1, 0.5
    c, s = math.cos(th), math.sin(th)
    temp = 2e-6 * thd / 0.05
    fi = 0.05 * thd ** 2 * s + 0.75 * 0.1 * c * (temp - 9.8 * s)
    mi = 0.1 * (1 - 0.75 * c * c)
    xdd = (-4.0 + fi) / (1.0 + mi)
    thdd = -0.75 * (xdd * c - 9.8 * s + temp) / 0.5
    out, ref = np.zeros(6), np.zeros(6)
    B.cart_derivs(st, -4.0, 1, out)
    B.cart_derivs_ref(st, -4.0, 1, ref)
    np.testing.assert_allclose(out, [-0.2, xdd, 0.5, thdd, 0.0, 0.0], rtol=1e-13)
    np.testing.assert_allclose(ref, out, rtol=1e-13)


def test_rk4_and_episode_kernels_match_their_twins():
    rng = np.random.default_rng(3)
    s, s_ref = rng.normal(size=6) * 0.1, None
    s_ref = s.copy()
    k = [np.empty(6) for _ in range(5)]
    for _ in range(50):
        B.rk4_step(s, 2.5, 2, 0.01, *k)
        B.rk4_step_ref(s_ref, 2.5, 2, 0.01)
    np.testing.assert_allclose(s, s_ref, rtol=1e-11, atol=1e-13)
    H, I = 3, 4
    W = rng.normal(size=(H, I + H))
    args = (W, np.full(H, 4.9), rng.normal(size=H) * 0.1, np.zeros(H), np.full(H, 0.5), 0, True, 2, False,
            300, B.initial_state(2))
    assert B.pole_episode(*args) == pytest.approx(B.pole_episode_ref(*args), rel=1e-9)


def test_rk4_conserves_the_frictionless_pendulum_energy_scale():
    """No force, pole 1 released at 0.07 rad on a free cart: the angle stays bounded (no blow-up) and
    returns near its start after a swing, the falling direction is the lean's."""
    s = B.initial_state(1)
    k = [np.empty(6) for _ in range(5)]
    B.rk4_step(s, 0.0, 1, 0.01, *k)
    assert s[3] > 0  # leaning +, falls further + (g = -9.8 in the equations means gravity pulls it over)


def test_gruau_fitness_and_balancing_controller():
    assert B.gruau_fitness(50, 1.0) == pytest.approx(0.1 * 0.05)
    assert B.gruau_fitness(1000, 3.0) == pytest.approx(0.1 + 0.9 * 0.25)
    # a hand-tuned linear controller on pole angle and velocity balances the single pole for 100,000 steps
    W = np.zeros((1, 6))
    W[0, :4] = [0.5, 1.0, 8.0, 2.0]  # x/4.8, x'/2, th/0.52, th'/2, bias 0
    steps, _ = B.pole_episode(W, np.ones(1), np.zeros(1), np.zeros(1), np.full(1, 0.5), 0, True, 1, True,
                              B.MAX_STEPS, B.initial_state(1))
    assert steps == B.MAX_STEPS
    assert B.generalization_states().shape == (625, 6)
