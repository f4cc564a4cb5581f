"""Rosenbrock W-method ROS34PW2: linearly implicit with an approximate Jacobian.

Why a W-method
--------------
With hydrodynamic interactions (``fluid.drag = rotne_prager``) the Jacobian
``df/dR = -M(R) K(R) + (dM/dR) F + dU0/dR`` (``K`` the elastic Hessian, ``M``
the RPY mobility) is dense; forming and factoring it would cost O(N^3) per
step. A W-method keeps its order with *any* matrix ``W`` in place of the
Jacobian (its order conditions hold separately for the elementary
differentials of ``f`` and of ``W``; Hairer & Wanner, Solving ODEs II, IV.7,
"W-methods"), so a cheap banded ``W`` costs no order. How close ``W`` is to
``J`` decides stability (how long a step the stiff modes allow) and the
error constants, including how well the embedded estimate tracks the error.

Which W (:func:`filsim.model.jacobian.approximate_jacobian`)
--------------------------------------
* local drag: ``W`` = :func:`filsim.model.jacobian.jacobian_band`, the
  exact Jacobian ``-mu0 K + dU0/dR``. The method is then an ordinary
  Rosenbrock method of order 3 (A-stable, stiffly accurate, ``R(-inf) = 0``).
* RPY drag: ``W = -D K + dU0/dR`` with ``D = blockdiag(sum_j M_ij)``
  (:func:`filsim.model.mobility.rpy_block_row_sums`), the local mobility a
  smooth force distribution feels: ``jacobian_band``'s rows for bead ``i``
  left-multiplied by ``D_i / mu0``. Same band, so the factorisation stays
  O(N); computing ``D`` costs about one right-hand side per step.

Why not ``W = jacobian_band`` (the self mobility ``mu0``) for RPY drag: on
``y' = lambda y`` with ``W = omega``, ROS34PW2's growth factor in the stiff
limit ``h omega -> -inf`` at fixed ``s = lambda/omega`` is ``|R| <= 1`` for
``0 < s < 1.9`` but 6.5 at ``s = 2``, 684 at ``s = 5``. With touching beads
(N = 256, d = a) the RPY mobility of long-wave modes is up to 8.5 ``mu0``
(eigenvalues of ``M/mu0`` from 0.19 to 8.5), so ``W = mu0``-scaled
underestimates it and the step is held at ``h ~ 1.8e-5`` (1.7e5 steps per
period, measured). ``D`` instead dominates ``M``: all eigenvalues of
``D^-1 M`` are in (0, 1] (proof in ``rpy_block_row_sums``), inside the
stable range, and the step is held by accuracy again.

What it costs: ``D`` overestimates the mobility of short-wave modes (down to
``s ~ 0.02``), and for a mode with ``s = 0.03-0.1`` and ``h lambda ~ 0.3-3``
the step's error is 2-25 times its embedded estimate (the mode relaxes too
slowly and both solutions agree about it). Measured at N = 256, mubar
3.35e5, sigma 1 (one core): from the paper's nearly straight start the error
at T/2 is about 15 tolerances, as with local drag (1.5e-6 at tol 1e-7, 0.47 s
per period, 641 steps); from a strongly bent start it is 350-600 tolerances
(6e-6 at tol 1e-8, 1.3 s per period). A W closer to ``J`` for short waves
(banded near-field blocks plus a spread far field, keeping ``W >= M``) is
the way to better error control.

Coefficients
------------
Rang & Angermann, "New Rosenbrock W-methods of order 3 for partial
differential algebraic equations of index 1", BIT Numer. Math. 45 (2005)
761-787, method ROS34PW2 (4 stages, order 3 for any ``W``, embedded order 2,
stiffly accurate, ``gamma`` the L-stability root of ``x^3 - 3x^2 + 3x/2 -
1/6``), as printed there and in PETSc's ``TSROSWRA34PW2``. They are kept in
the paper's form::

    (I - h gamma W) k_i = h f(t + alpha_i h, y + sum_j alpha_ij k_j)
                          + h W sum_{j<i} gamma_ij k_j + h^2 gamma_i df/dt,
    y_new = y + sum b_i k_i,    error = sum (b_i - bhat_i) k_i,

and transformed once, at import, to the form the kernel uses (that of
:mod:`filsim.integrate.rosenbrock`, Hairer & Wanner IV.7 eq. 7.25: with
``Gamma`` lower triangular with ``gamma`` on its diagonal, ``A = alpha
Gamma^-1``, ``C = diag(1/gamma) - Gamma^-1``, ``m = b Gamma^-1``, ``e = (b -
bhat) Gamma^-1``). The transformation uses only ``K_i = sum_j gamma_ij k_j``,
never ``W = df/dy``, so it is exact for W-methods. The shear's explicit time
dependence enters through the exact ``df/dt`` (the autonomised system's
``W`` may have the exact time column).

The eight W-method order conditions up to order 3 (with ``alpha_i``,
``gamma'_i`` the row sums of ``alpha``, ``Gamma``): ``sum b_i = 1``;
``b.alpha_ = 1/2``, ``b.gamma'_ = 0``; ``b.alpha_^2 = 1/3``, ``b alpha
alpha_ = 1/6``, ``b alpha gamma'_ = 0``, ``b Gamma alpha_ = 0``, ``b Gamma
gamma'_ = 0``, are checked in ``tests/test_nonlocal.py`` together with the
observed order 3 with the exact, the self-mobility, the row-sum and a zero
``W``.
"""

from __future__ import annotations

import numpy as np

# the choices of W live with the Jacobian; re-exported for studies and tests
from ..model.jacobian import W_AUTO, W_LOCAL, W_ROW_SUM, W_ZERO  # noqa: F401
from . import rosenbrock
from .rosenbrock import RosenbrockTableau

ORDER = 3
EMBEDDED_ORDER = 2

# Rang & Angermann (2005), ROS34PW2; the standard (alpha, Gamma, b, bhat) form.
GAMMA = 4.3586652150845900e-01
ALPHA = np.array(
    [
        [0.0, 0.0, 0.0, 0.0],
        [8.7173304301691801e-01, 0.0, 0.0, 0.0],
        [8.4457060015369423e-01, -1.1299064236484185e-01, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
    ]
)
BIG_GAMMA = np.array(
    [
        [GAMMA, 0.0, 0.0, 0.0],
        [-8.7173304301691801e-01, GAMMA, 0.0, 0.0],
        [-9.0338057013044082e-01, 5.4180672388095326e-02, GAMMA, 0.0],
        [2.4212380706095346e-01, -1.2232505839045147e00, 5.4526025533510214e-01, GAMMA],
    ]
)
B = np.array([2.4212380706095346e-01, -1.2232505839045147e00, 1.5452602553351020e00, GAMMA])
B_HAT = np.array(
    [
        3.7810903145819369e-01,
        -9.6042292212423178e-02,
        5.0000000000000000e-01,
        2.1793326075422950e-01,
    ]
)


def transformed_tableau(
    name: str,
    order: int,
    error_order: int,
    gamma: float,
    alpha: np.ndarray,
    big_gamma: np.ndarray,
    b: np.ndarray,
    b_hat: np.ndarray,
) -> RosenbrockTableau:
    """The kernel's (A, C, m, e) form of a method given as (alpha, Gamma, b, bhat)."""
    s = b.size
    inv = np.linalg.inv(big_gamma)
    a = np.tril(alpha @ inv, -1)
    c = np.tril(np.diag(np.full(s, 1.0 / gamma)) - inv, -1)
    m = b @ inv
    if np.allclose(b, alpha[-1] + big_gamma[-1], rtol=0.0, atol=1e-15):
        # stiffly accurate: m is A's last row plus a unit increment; store it exactly so
        m = np.append(a[-1, :-1], 1.0)
    e = (b - b_hat) @ inv
    return RosenbrockTableau(
        name=name,
        order=order,
        error_order=error_order,
        gamma=gamma,
        a=a,
        c=c,
        m=m,
        e=e,
        alpha=alpha.sum(axis=1),
        gamma_sum=big_gamma.sum(axis=1),
        new_f=np.ones(s, dtype=bool),
    )


# the step controller's exponent is 1/(EMBEDDED_ORDER + 1) = 1/ORDER
ROS34PW2 = transformed_tableau(
    "ros34pw2", ORDER, EMBEDDED_ORDER + 1, GAMMA, ALPHA, BIG_GAMMA, B, B_HAT
)


_ARRAYS = (
    ROS34PW2.gamma,
    ROS34PW2.a,
    ROS34PW2.c,
    ROS34PW2.m,
    ROS34PW2.e,
    ROS34PW2.alpha,
    ROS34PW2.gamma_sum,
    ROS34PW2.new_f,
)
_EXPONENT = 1.0 / ROS34PW2.error_order


def advance(y, t0, t1, h, rtol, atol, fparams, iparams, max_steps, counters, w_kind=W_AUTO):
    """Integrate ``y`` in place from ``t0`` to exactly ``t1`` with ROS34PW2.

    Contract of :func:`filsim.integrate.cash_karp.advance`; ``n_jac`` counts
    evaluations of ``W``, ``n_lu`` its factorisations, ``n_rhs`` right-hand
    sides (4 per attempt). ``w_kind`` picks ``W`` (``W_AUTO``: the module
    docstring's choice; the others are for studies and tests).
    """
    return rosenbrock.advance(
        y, t0, t1, h, rtol, atol, fparams, iparams, max_steps, counters, *_ARRAYS, w_kind, _EXPONENT
    )
