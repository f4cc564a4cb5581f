"""CVODE (scikit-sundae) and SciPy solvers behind the ``advance`` contract.

The test problem is a small, stiff filament: N = 16 beads in 2-D, periodic
shear (S = omega = 2, eta = 10), bead diameter d = 0.005, K = 16 and
mubar = 3.35e5 as in the production scene, but with L = 1.28 spread over only
16 beads. (With L = 0.08 the stiffest eigenvalue is only ~50 and the problem
is hardly stiff; with L = 1.28 it is ~870, so that lambda_max * T/4 ~ 700
and the implicit solvers take steps with lambda_max * h ~ 10-20, where an
explicit method would be unstable.)
The initial shape is a circular arc with exact rest-length bonds, slightly
bent (0.05 rad per joint).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.sparse as sp

from filsim.integrate import METHODS, N_COUNTERS, Method
from filsim.integrate._common import (
    C_JAC,
    C_LU,
    C_REJECTED,
    C_RHS,
    C_SOLVE,
    C_STEPS,
    STATUS_MAX_STEPS,
    STATUS_NOT_FINITE,
    STATUS_OK,
)
from filsim.integrate.cvode import band_into_full
from filsim.integrate.scipy_ivp import (
    BENCH_METHODS,
    band_csc_pattern,
    band_to_packed,
    bench_methods,
)
from filsim.model.jacobian import band_to_dense, jacobian_band

N_BEADS = 16
DIM = 2
LENGTH = 1.28
DIAMETER = 0.005
MUBAR = 3.35e5
VISCOSITY = 10.0
SHEAR = 2.0
OMEGA = 2.0
K = 16.0
QUARTER = 0.25 * 2.0 * math.pi / OMEGA

EXTERNAL = ["cvode", "scipy_bdf", "scipy_radau", "scipy_lsoda"]


def _method(name: str) -> Method:
    return METHODS[name] if name in METHODS else BENCH_METHODS[name]


def _problem():
    a = LENGTH / (N_BEADS - 1)
    bending = 8.0 * math.pi * VISCOSITY * SHEAR * LENGTH**4 / MUBAR
    stretch = K * bending / a**2
    mu0 = 1.0 / (3.0 * math.pi * VISCOSITY * DIAMETER)
    fparams = np.array([mu0, bending / a, stretch / a, a, SHEAR, OMEGA])
    iparams = np.array([N_BEADS, DIM, 2, 0], dtype=np.int64)  # periodic shear, local drag
    angles = 0.3 + 0.05 * (np.arange(N_BEADS - 1) - 0.5 * (N_BEADS - 2))
    pos = np.zeros((N_BEADS, DIM))
    pos[1:] = np.cumsum(a * np.stack([np.cos(angles), np.sin(angles)], axis=1), axis=0)
    pos -= pos.mean(axis=0)
    return pos.ravel(), fparams, iparams


def _run(name, y0, t1, h=0.0, tol=1e-8, max_steps=100_000, fparams=None, iparams=None):
    y_def, f_def, i_def = _problem()
    y = np.array(y0, dtype=float, copy=True)
    counters = np.zeros(N_COUNTERS, dtype=np.int64)
    status, h_next, t_reached = _method(name).advance(
        y,
        0.0,
        t1,
        h,
        tol,
        tol,
        f_def if fparams is None else fparams,
        i_def if iparams is None else iparams,
        max_steps,
        counters,
    )
    return y, status, h_next, t_reached, counters


@pytest.fixture(scope="module")
def reference():
    y0, _, _ = _problem()
    y, status, _, t_reached, _ = _run("rodas4", y0, QUARTER, tol=1e-10)
    assert status == STATUS_OK and t_reached == QUARTER
    return y0, y


def test_problem_is_stiff():
    y0, fparams, iparams = _problem()
    half = 3 * DIM - 1
    band = np.zeros((y0.size, 2 * half + 1))
    jacobian_band(0.0, y0, fparams, iparams, band)
    lam = np.abs(np.linalg.eigvals(band_to_dense(band, y0.size, half))).max()
    assert lam * QUARTER > 500.0


def test_registration():
    cv = METHODS["cvode"]
    assert cv.name == "cvode" and cv.implicit and cv.order == 5
    assert "CVODE" in cv.description
    assert bench_methods() is BENCH_METHODS
    assert set(BENCH_METHODS) == {"scipy_bdf", "scipy_radau", "scipy_lsoda"}
    for name, method in BENCH_METHODS.items():
        assert isinstance(method, Method) and method.name == name and method.implicit
        assert name not in METHODS


@pytest.mark.parametrize("name", EXTERNAL)
def test_agrees_with_tight_rodas4(name, reference):
    """Requested rtol = atol = 1e-8; compared with RODAS4 at 1e-10 over a quarter period.

    The per-component error scale the solvers control is
    ``atol + rtol |y|`` <= 1e-8 (1 + max|y|) ~ 1.6e-8. On this damped problem
    the global error of a tolerance-proportional solver stays within a modest
    multiple of that (observed 0.005x to 4x for these four solvers), so 100x
    is a safe bound that still means something: it is ~2e-5 of the distance
    the beads travel in the interval (0.077), so stopping short of t1 or
    losing a step would fail. The reference's own error (~1e-9) is negligible.
    """
    y0, y_ref = reference
    y, status, h_next, t_reached, _ = _run(name, y0, QUARTER, tol=1e-8)
    assert status == STATUS_OK
    assert t_reached == QUARTER
    assert np.isfinite(h_next) and h_next > 0.0
    bound = 100.0 * (1e-8 + 1e-8 * np.abs(y_ref).max())
    assert np.abs(y - y_ref).max() < bound
    assert np.abs(y - y0).max() > 1e3 * bound  # the state really moved


@pytest.mark.parametrize("name", EXTERNAL)
def test_counters_added_and_exact_landing(name):
    y0, _, _ = _problem()
    t1 = 0.3 * QUARTER
    y, status, _, t_reached, counters = _run(name, y0, t1, tol=1e-7)
    assert status == STATUS_OK
    assert t_reached == t1
    assert counters[C_STEPS] > 0 and counters[C_RHS] > counters[C_STEPS]
    assert counters[C_JAC] > 0 and counters[C_LU] >= counters[C_JAC]
    if name == "cvode":
        # one Newton iteration = one RHS call and one linear solve
        assert counters[C_STEPS] <= counters[C_SOLVE] < counters[C_RHS]
    else:
        assert counters[C_SOLVE] == 0 and counters[C_REJECTED] == 0  # not reported
    # counters accumulate across calls (the runs are deterministic)
    first = counters.copy()
    status2, _, _ = _method(name).advance(
        y0.copy(), 0.0, t1, 0.0, 1e-7, 1e-7, *_problem()[1:], 100_000, counters
    )
    assert status2 == STATUS_OK
    np.testing.assert_array_equal(counters, 2 * first)


@pytest.mark.parametrize("name", EXTERNAL)
def test_first_step_is_used(name):
    y0, _, _ = _problem()
    _, status, _, t_reached, counters = _run(name, y0, QUARTER, h=1e-6, max_steps=1)
    assert status == STATUS_MAX_STEPS
    assert counters[C_STEPS] == 1
    assert t_reached == pytest.approx(1e-6, rel=1e-12)


@pytest.mark.parametrize("name", EXTERNAL)
def test_max_steps_leaves_state_at_t_reached(name):
    y0, _, _ = _problem()
    y, status, _, t_reached, counters = _run(name, y0, QUARTER, h=1e-3, max_steps=3)
    assert status == STATUS_MAX_STEPS
    assert counters[C_STEPS] == 3
    assert 0.0 < t_reached < QUARTER
    y_ref, status_ref, _, _, _ = _run("rodas4", y0, t_reached, tol=1e-12)
    assert status_ref == STATUS_OK
    assert np.abs(y - y_ref).max() < 1e-6
    assert np.abs(y - y0).max() > 1e-5


@pytest.mark.parametrize("name", EXTERNAL)
def test_nan_initial_state_is_reported(name):
    y0, _, _ = _problem()
    y0[3] = np.nan
    _, status, _, t_reached, _ = _run(name, y0, QUARTER)
    assert status == STATUS_NOT_FINITE
    assert t_reached == 0.0


@pytest.mark.parametrize("name", EXTERNAL)
def test_nonfinite_right_hand_side_is_reported(name):
    """A finite state whose velocity is NaN (NaN shear rate) fails cleanly."""
    y0, fparams, iparams = _problem()
    fparams = fparams.copy()
    fparams[4] = np.nan
    y, status, _, t_reached, _ = _run(name, y0, QUARTER, fparams=fparams, iparams=iparams)
    assert status == STATUS_NOT_FINITE
    assert t_reached == 0.0
    np.testing.assert_array_equal(y, y0)


@pytest.mark.parametrize("name", EXTERNAL)
def test_coincident_beads_do_not_raise(name):
    """Zero bond length makes the numba kernels divide by zero; report, don't raise."""
    y0, _, _ = _problem()
    y0[2:4] = y0[0:2]
    _, status, _, _, _ = _run(name, y0, QUARTER)
    assert status == STATUS_NOT_FINITE


def _random_band(n, half, seed=0):
    rng = np.random.default_rng(seed)
    band = rng.standard_normal((n, 2 * half + 1))
    for r in range(n):  # zero the slots that fall outside the matrix
        for k in range(2 * half + 1):
            if not 0 <= r + k - half < n:
                band[r, k] = 0.0
    return band


def test_band_into_full_fills_only_the_band():
    n, half = 12, 5
    band = _random_band(n, half)
    full = np.full((n, n), 7.0)
    band_into_full(band, half, full)
    dense = band_to_dense(band, n, half)
    rows, cols = np.indices((n, n))
    inside = np.abs(rows - cols) <= half
    np.testing.assert_array_equal(full[inside], dense[inside])
    assert np.all(full[~inside] == 7.0)


def test_scipy_jacobian_formats():
    n, half = 40, 5
    band = _random_band(n, half, seed=1)
    dense = band_to_dense(band, n, half)
    packed = band_to_packed(band, half)
    for r in range(n):
        for c in range(max(0, r - half), min(n, r + half + 1)):
            assert packed[half + r - c, c] == dense[r, c]
    indices, indptr, take = band_csc_pattern(n, half)
    mat = sp.csc_matrix((band.ravel()[take], indices, indptr), shape=(n, n))
    np.testing.assert_array_equal(mat.toarray(), dense)


@pytest.mark.parametrize("name", ["scipy_bdf", "scipy_radau"])
def test_sparse_jacobian_path_matches_dense(name, monkeypatch, reference):
    """The sparse Jacobian used for n > 200 gives the same solution as the dense one."""
    import filsim.integrate.scipy_ivp as scipy_ivp

    y0, y_ref = reference
    t1 = 0.3 * QUARTER
    y_dense, status_dense, _, _, c_dense = _run(name, y0, t1)
    monkeypatch.setattr(scipy_ivp, "SPARSE_MIN_SIZE", 1)
    y_sparse, status_sparse, _, _, c_sparse = _run(name, y0, t1)
    assert status_dense == status_sparse == STATUS_OK
    assert np.abs(y_sparse - y_dense).max() < 1e-10
    assert c_sparse[C_STEPS] == pytest.approx(c_dense[C_STEPS], abs=2)
