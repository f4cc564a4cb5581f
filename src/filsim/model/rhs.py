"""Right-hand side ``dR/dt = mu0 * F(R) + U0(R, t)`` and its packed parameters.

Kernels receive the model as two small arrays so that every integrator can
call the same function without Python objects (numba cannot take a dataclass):

``fparams`` (float64): ``[mu0, k_bend, k_stretch, rest_length, shear_rate, omega,
viscosity, bead_radius]``
    mobility 1/(3 pi eta d) [1/(viscosity length)], B/a [energy], H/a
    [energy/length^2], a [length], S [1/time], omega [1/time], eta
    [viscosity], d/2 [length] (the last two are read only by non-local drag).
``iparams`` (int64): ``[n_beads, dim, flow_kind, drag_kind]``.

The flow is ``U0 = gdot(t) * y * x_hat`` (paper eq. 1) with ``gdot = S`` for
steady shear and ``S sin(omega t)`` for periodic shear; ``flow_kind = none``
skips it entirely. Drag: ``local`` (isotropic, ``mu0 F``, the paper's model)
or ``rotne_prager`` (``M(R) F`` with the Rotne-Prager-Yamakawa mobility,
:mod:`filsim.model.mobility`, O(N^2)). A local-drag call pays one integer
comparison for the choice. The banded Jacobian (:mod:`filsim.model.jacobian`)
is that of local drag; with ``rotne_prager`` it is only an approximation
(the W-method ``ros34pw2`` is built for that).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .forces import elastic_forces
from .mobility import rpy_velocities_serial

# fparams layout
P_MU0 = 0
P_KBEND = 1
P_KSTRETCH = 2
P_REST = 3
P_SHEAR = 4
P_OMEGA = 5
P_VISCOSITY = 6
P_RADIUS = 7
N_FPARAMS = 8

# iparams layout
I_NBEADS = 0
I_DIM = 1
I_FLOW = 2
I_DRAG = 3
N_IPARAMS = 4

FLOW_NONE = 0
FLOW_STEADY = 1
FLOW_PERIODIC = 2
FLOW_KINDS = {"none": FLOW_NONE, "steady_shear": FLOW_STEADY, "periodic_shear": FLOW_PERIODIC}

DRAG_LOCAL = 0
DRAG_ROTNE_PRAGER = 1
DRAG_KINDS = {"local": DRAG_LOCAL, "rotne_prager": DRAG_ROTNE_PRAGER}


@njit(cache=True, error_model="numpy")
def shear_rate_at(t, fparams, flow_kind):
    """Shear rate gdot(t) [1/time] of the background flow."""
    if flow_kind == FLOW_STEADY:
        return fparams[P_SHEAR]
    if flow_kind == FLOW_PERIODIC:
        return fparams[P_SHEAR] * np.sin(fparams[P_OMEGA] * t)
    return 0.0


@njit(cache=True, error_model="numpy")
def shear_rate_rate(t, fparams, flow_kind):
    """Time derivative d(gdot)/dt [1/time^2] of the shear rate."""
    if flow_kind == FLOW_PERIODIC:
        return fparams[P_SHEAR] * fparams[P_OMEGA] * np.cos(fparams[P_OMEGA] * t)
    return 0.0


@njit(cache=True, error_model="numpy")
def rhs(t, positions, fparams, iparams, out):
    """Write the bead velocities ``dR/dt`` (flat, interleaved) into ``out``."""
    n_beads = iparams[I_NBEADS]
    dim = iparams[I_DIM]
    if iparams[I_DRAG] == DRAG_ROTNE_PRAGER:
        _rotne_prager_rhs(t, positions, fparams, iparams, out)
        return
    if dim == 2:
        _planar_local_rhs(t, positions, fparams, iparams, out)
        return
    elastic_forces(
        positions,
        n_beads,
        dim,
        fparams[P_KBEND],
        fparams[P_KSTRETCH],
        fparams[P_REST],
        out,
    )
    mu0 = fparams[P_MU0]
    for k in range(n_beads * dim):
        out[k] *= mu0
    flow_kind = iparams[I_FLOW]
    if flow_kind != FLOW_NONE:
        gdot = shear_rate_at(t, fparams, flow_kind)
        for i in range(n_beads):
            out[dim * i] += gdot * positions[dim * i + 1]


@njit(cache=True, error_model="numpy")
def _planar_local_rhs(t, positions, fparams, iparams, out):
    """:func:`rhs` of a planar filament with local drag in one pass over the bonds.

    The same arithmetic as :func:`filsim.model.forces.elastic_forces` followed by
    the drag and the flow, in the same order (so the result is the same to the
    bit), but with the previous two bonds carried in scalars instead of three
    temporary arrays: twice as fast at N = 256 (2.0 against 4.2 us per call),
    and the right-hand side is called 1.3-1.5 times per NDF step.
    """
    n_beads = iparams[I_NBEADS]
    mu0 = fparams[P_MU0]
    k_bend = fparams[P_KBEND]
    k_stretch = fparams[P_KSTRETCH]
    rest = fparams[P_REST]
    flow_kind = iparams[I_FLOW]
    gdot = shear_rate_at(t, fparams, flow_kind) if flow_kind != FLOW_NONE else 0.0
    # bond i-1: unit vector, k_bend / length, gradient dH/db so far; bond i-2: gradient
    ux_prev = 0.0
    uy_prev = 0.0
    kb_len_prev = 0.0
    gx_prev = 0.0
    gy_prev = 0.0
    gx_prev2 = 0.0
    gy_prev2 = 0.0
    for i in range(n_beads - 1):
        dx = positions[2 * i + 2] - positions[2 * i]
        dy = positions[2 * i + 3] - positions[2 * i + 1]
        length = np.sqrt(dx * dx + dy * dy)
        ux = dx / length
        uy = dy / length
        coef = k_stretch * (length - rest)
        gx = coef * ux
        gy = coef * uy
        kb_len = k_bend / length
        if i >= 1:
            # the joint between bonds i-1 and i; after it bond i-1 is complete
            dot = ux * ux_prev + uy * uy_prev
            gx_prev -= kb_len_prev * (ux - dot * ux_prev)
            gy_prev -= kb_len_prev * (uy - dot * uy_prev)
            gx -= kb_len * (ux_prev - dot * ux)
            gy -= kb_len * (uy_prev - dot * uy)
            fx = 0.0 + gx_prev
            fy = 0.0 + gy_prev
            if i >= 2:
                fx -= gx_prev2
                fy -= gy_prev2
            out[2 * i - 2] = fx * mu0 + gdot * positions[2 * i - 1]
            out[2 * i - 1] = fy * mu0
        gx_prev2 = gx_prev
        gy_prev2 = gy_prev
        gx_prev = gx
        gy_prev = gy
        ux_prev = ux
        uy_prev = uy
        kb_len_prev = kb_len
    # the last two beads: bond n-2 complete, no bond after the last bead
    last = n_beads - 1
    fx = 0.0 + gx_prev
    fy = 0.0 + gy_prev
    if last >= 2:
        fx -= gx_prev2
        fy -= gy_prev2
    out[2 * last - 2] = fx * mu0 + gdot * positions[2 * last - 1]
    out[2 * last - 1] = fy * mu0
    out[2 * last] = (0.0 - gx_prev) * mu0 + gdot * positions[2 * last + 1]
    out[2 * last + 1] = (0.0 - gy_prev) * mu0


@njit(cache=True, error_model="numpy")
def _rotne_prager_rhs(t, positions, fparams, iparams, out):
    """``out = M(R) F(R) + U0``: :func:`rhs` with the RPY mobility instead of ``mu0``."""
    n_beads = iparams[I_NBEADS]
    dim = iparams[I_DIM]
    forces = np.empty(n_beads * dim)
    elastic_forces(
        positions,
        n_beads,
        dim,
        fparams[P_KBEND],
        fparams[P_KSTRETCH],
        fparams[P_REST],
        forces,
    )
    # one thread: see filsim.model.mobility, "Threads"
    rpy_velocities_serial(
        positions, forces, n_beads, dim, fparams[P_VISCOSITY], fparams[P_RADIUS], out
    )
    flow_kind = iparams[I_FLOW]
    if flow_kind != FLOW_NONE:
        gdot = shear_rate_at(t, fparams, flow_kind)
        for i in range(n_beads):
            out[dim * i] += gdot * positions[dim * i + 1]


@njit(cache=True, error_model="numpy")
def rhs_time_derivative(t, positions, fparams, iparams, out):
    """Write the explicit time derivative ``df/dt`` of the right-hand side."""
    n_beads = iparams[I_NBEADS]
    dim = iparams[I_DIM]
    for k in range(n_beads * dim):
        out[k] = 0.0
    flow_kind = iparams[I_FLOW]
    if flow_kind == FLOW_PERIODIC:
        rate = shear_rate_rate(t, fparams, flow_kind)
        for i in range(n_beads):
            out[dim * i] = rate * positions[dim * i + 1]


def is_autonomous(iparams) -> bool:
    """True when the right-hand side does not depend on time explicitly."""
    return int(iparams[I_FLOW]) != FLOW_PERIODIC
