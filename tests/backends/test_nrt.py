"""backends.nrt.borrow: a view without reference counts that reads and writes the array it was made from."""

from __future__ import annotations

import numba as nb
import numpy as np
import pytest
from numba.core import config

from backends.nrt import borrow, borrow_jit, borrow_py


@nb.njit
def _add_rows(a, out):
    """out[b] += b * a[b] per world through borrowed per-world views, via a helper taking the views."""
    a_ = borrow(a)
    out_ = borrow(out)
    for b in range(a.shape[0]):
        _axpy(float(b), a_[b], out_[b])


@nb.njit
def _axpy(s, x, y):
    for i in range(x.shape[0]):
        y[i] += s * x[i]


@nb.njit
def _scratch_sum(n):
    """Scratch borrowed inside the loop where its own variable is live (the pattern of step_worlds)."""
    tmp = np.empty(n)
    total = 0.0
    for k in range(3):
        v = borrow(tmp)
        for i in range(n):
            v[i] = i + k
        total += tmp.sum()
    return total


def test_borrowed_views_read_and_write_the_original():
    a = np.arange(12.0).reshape(3, 4)
    out = np.ones((3, 4))
    _add_rows(a, out)
    np.testing.assert_array_equal(out, 1.0 + np.arange(3.0)[:, None] * a)
    # non-contiguous views keep their strides
    big = np.arange(24.0).reshape(3, 8)
    out2 = np.zeros((3, 4))
    _add_rows(big[:, ::2], out2)
    np.testing.assert_array_equal(out2, np.arange(3.0)[:, None] * big[:, ::2])


def test_borrowed_scratch_known_sum():
    # sum over k of sum_i (i + k), n = 5: 3 * 10 + 5 * (0 + 1 + 2)
    assert _scratch_sum(5) == 45.0


def test_plain_python_borrow_is_the_identity():
    a = np.zeros(3)
    assert borrow_py(a) is a
    assert borrow is (borrow_py if config.DISABLE_JIT else borrow_jit)


@pytest.mark.skipif(config.DISABLE_JIT, reason="typing happens only when compiled")
def test_borrow_rejects_what_is_not_an_array():
    @nb.njit
    def bad(x):
        return borrow(x)

    with pytest.raises(nb.core.errors.TypingError):
        bad(1.0)
