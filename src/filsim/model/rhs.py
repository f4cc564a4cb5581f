"""Right-hand side ``dR/dt = mu0 * F(R) + U0(R, t)`` and its packed parameters.

Kernels receive the model as two small arrays so that every integrator can
call the same function without Python objects (numba cannot take a dataclass):

``fparams`` (float64): ``[mu0, k_bend, k_stretch, rest_length, shear_rate, omega]``
    mobility 1/(3 pi eta d) [1/(viscosity length)], B/a [energy], H/a
    [energy/length^2], a [length], S [1/time], omega [1/time].
``iparams`` (int64): ``[n_beads, dim, flow_kind, drag_kind]``.

The flow is ``U0 = gdot(t) * y * x_hat`` (paper eq. 1) with ``gdot = S`` for
steady shear and ``S sin(omega t)`` for periodic shear; ``flow_kind = none``
skips it entirely. Local isotropic drag is the only drag model in this module.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .forces import elastic_forces

# fparams layout
P_MU0 = 0
P_KBEND = 1
P_KSTRETCH = 2
P_REST = 3
P_SHEAR = 4
P_OMEGA = 5
N_FPARAMS = 6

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
DRAG_KINDS = {"local": DRAG_LOCAL}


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
