"""Rotne-Prager-Yamakawa (RPY) mobility between the beads: non-local hydrodynamics.

With hydrodynamic interactions the bead velocities are ``dR_i/dt = sum_j
M_ij F_j + U0(R_i)`` instead of ``mu0 F_i + U0(R_i)``. For beads of radius
``a_b = d/2`` in a fluid of viscosity ``eta`` (Rotne & Prager 1969,
Yamakawa 1970; the overlap form of Wajnryb, Mizerski, Zuk & Szymczak,
J. Fluid Mech. 731, R3, 2013), with ``r = R_i - R_j``, ``r = |r|`` and
``rr = r r^T / r^2``:

* self, ``i = j``: ``M_ii = I / (6 pi eta a_b) = mu0 I`` (``mu0 = 1/(3 pi eta d)``,
  the local-drag mobility);
* apart, ``r >= 2 a_b``::

      M_ij = 1/(8 pi eta r) [ (1 + 2 a_b^2/(3 r^2)) I + (1 - 2 a_b^2/r^2) rr ]

* overlapping, ``r < 2 a_b``::

      M_ij = 1/(6 pi eta a_b) [ (1 - 9 r/(32 a_b)) I + (3 r/(32 a_b)) rr ]

The two branches agree at ``r = 2 a_b`` (``mu0 [(7/16) I + (3/16) rr]``), and
the ``3N x 3N`` matrix is symmetric positive definite for every configuration
(that is what the RPY construction guarantees, overlaps included), so the
elastic energy can only decrease without flow: ``dH/dt = -F . M F <= 0``.
Far apart the tensor tends to the Stokeslet ``(I + rr)/(8 pi eta r)`` with a
relative correction of order ``a_b^2/r^2``.

A 2-D filament lies in the z = 0 plane of 3-D space: its separations have no
z component, so the in-plane 2x2 block of the 3-D tensor is exact and the
z forces (zero) do not enter; the kernels simply drop the third component.

State layout is that of :mod:`filsim.model.forces`: flat, interleaved,
``positions[dim * i + c]``. The product is O(N^2) and matrix free, with a
branch-free inner loop over beads that LLVM vectorises (about 5 ns per pair
on one core: 0.3 ms at N = 256).

Threads. :func:`rpy_velocities` runs in parallel over the receiving bead
(numba ``prange``; each thread owns the rows it writes, so there are no races
and the result does not depend on the number of threads), and
:func:`rpy_velocities_serial` is the same arithmetic on one thread. The
right-hand side (:func:`filsim.model.rhs.rhs`) calls the *serial* one, for
two measured reasons:

* numba (0.68) writes a broken on-disk cache entry for a ``cache=True``
  kernel compiled against a callee, loaded from the cache, that contains a
  ``prange`` loop: with ``rhs`` calling the parallel product, a process that
  compiled ``rosenbrock.advance`` or ``cash_karp.advance`` after ``rhs`` had
  been cached by another process left an entry that segfaults in the next
  process that loads it (reproduced for both; with the serial product here
  the same sequence runs clean).
* OpenMP's spinning barriers under oversubscription (several runs, or other
  jobs, on the cores numba's threads want): 2 threads took 12-18 ms per
  product at N = 256 on a loaded 2-core machine, against 0.35 ms serially.

Use the parallel product directly (from Python, or from kernels that are not
cached) for large N on cores of your own.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

# Reassociation and contraction let LLVM vectorise the inner loop over beads;
# "nnan"/"ninf" are left out so that a non-finite state still propagates.
_FASTMATH = {"contract", "arcp", "reassoc", "nsz", "afn"}

# Below this many beads the O(N^2) product (~5 ns per pair) is cheaper than
# waking the thread pool (~10 us), and rpy_velocities runs on one thread.
PARALLEL_MIN_BEADS = 48


@njit(cache=True, error_model="numpy")
def rpy_coefficients(r, eta, radius):
    """Return ``(c_iso, c_rr)`` with ``M_ij = c_iso I + c_rr r r^T`` at distance ``r > 0``.

    ``c_rr`` multiplies the *unnormalised* dyad ``r r^T`` (units 1/(viscosity
    length^3)); ``c_iso`` is a mobility [1/(viscosity length)].
    """
    if r >= 2.0 * radius:
        s = radius * radius / (r * r)
        c_far = 1.0 / (8.0 * math.pi * eta * r)
        return c_far * (1.0 + 2.0 * s / 3.0), c_far * (1.0 - 2.0 * s) / (r * r)
    mu0 = 1.0 / (6.0 * math.pi * eta * radius)
    return mu0 * (1.0 - 9.0 * r / (32.0 * radius)), mu0 * 3.0 / (32.0 * radius * r)


@njit(cache=True, error_model="numpy")
def rpy_matrix(positions, n, dim, eta, radius):
    """Dense mobility ``M`` (n*dim, n*dim) for flat interleaved ``positions``.

    For tests and small ``n``; blocks as in the module docstring.
    """
    size = n * dim
    mat = np.zeros((size, size))
    mu0 = 1.0 / (6.0 * math.pi * eta * radius)
    sep = np.empty(dim)
    for i in range(n):
        for c in range(dim):
            mat[dim * i + c, dim * i + c] = mu0
        for j in range(i + 1, n):
            r2 = 0.0
            for c in range(dim):
                sep[c] = positions[dim * i + c] - positions[dim * j + c]
                r2 += sep[c] * sep[c]
            c_iso, c_rr = rpy_coefficients(np.sqrt(r2), eta, radius)
            for a in range(dim):
                for b in range(dim):
                    val = c_rr * sep[a] * sep[b]
                    if a == b:
                        val += c_iso
                    mat[dim * i + a, dim * j + b] = val
                    mat[dim * j + b, dim * i + a] = val
    return mat


@njit(cache=True, error_model="numpy")
def beads_soa(positions, forces, n, dim, soa):
    """Fill ``soa`` (6, n) with x, y, z and Fx, Fy, Fz from flat interleaved arrays.

    A 2-D filament (``dim = 2``) is placed in z = 0 with zero z-force; the
    passive tracers (:mod:`filsim.tracers`) use the same layout.
    """
    for i in range(n):
        for c in range(3):
            if c < dim:
                soa[c, i] = positions[dim * i + c]
                soa[3 + c, i] = forces[dim * i + c]
            else:
                soa[c, i] = 0.0
                soa[3 + c, i] = 0.0


@njit(cache=True, error_model="numpy", fastmath=_FASTMATH)
def _row_sum(i, lo, hi, soa, dim, radius, c_far, mu0):
    """``sum_{lo <= j < hi} M_ij F_j`` for bead ``i`` (``i`` not in the range).

    Branch-free in ``j`` (both forms are computed and one selected), so that
    the loop vectorises. Returns the three components.
    """
    xi = soa[0, i]
    yi = soa[1, i]
    zi = soa[2, i]
    two_a = 2.0 * radius
    a2 = radius * radius
    near_rr = mu0 * 3.0 / (32.0 * radius)
    near_lin = mu0 * 9.0 / (32.0 * radius)
    ux = 0.0
    uy = 0.0
    uz = 0.0
    if dim == 2:
        for j in range(lo, hi):
            dx = xi - soa[0, j]
            dy = yi - soa[1, j]
            fx = soa[3, j]
            fy = soa[4, j]
            r2 = dx * dx + dy * dy
            inv_r = 1.0 / np.sqrt(r2)
            r = r2 * inv_r
            s = a2 * inv_r * inv_r
            far = r >= two_a
            c_iso = c_far * inv_r * (1.0 + (2.0 / 3.0) * s) if far else mu0 - near_lin * r
            c_rr = c_far * inv_r * inv_r * inv_r * (1.0 - 2.0 * s) if far else near_rr * inv_r
            proj = c_rr * (dx * fx + dy * fy)
            ux += c_iso * fx + proj * dx
            uy += c_iso * fy + proj * dy
    else:
        for j in range(lo, hi):
            dx = xi - soa[0, j]
            dy = yi - soa[1, j]
            dz = zi - soa[2, j]
            fx = soa[3, j]
            fy = soa[4, j]
            fz = soa[5, j]
            r2 = dx * dx + dy * dy + dz * dz
            inv_r = 1.0 / np.sqrt(r2)
            r = r2 * inv_r
            s = a2 * inv_r * inv_r
            far = r >= two_a
            c_iso = c_far * inv_r * (1.0 + (2.0 / 3.0) * s) if far else mu0 - near_lin * r
            c_rr = c_far * inv_r * inv_r * inv_r * (1.0 - 2.0 * s) if far else near_rr * inv_r
            proj = c_rr * (dx * fx + dy * fy + dz * fz)
            ux += c_iso * fx + proj * dx
            uy += c_iso * fy + proj * dy
            uz += c_iso * fz + proj * dz
    return ux, uy, uz


@njit(cache=True, error_model="numpy")
def _bead_velocity(i, soa, n, dim, radius, c_far, mu0, out):
    """Write ``sum_j M_ij F_j`` for bead ``i`` into ``out[dim*i : dim*i + dim]``."""
    ax, ay, az = _row_sum(i, 0, i, soa, dim, radius, c_far, mu0)
    bx, by, bz = _row_sum(i, i + 1, n, soa, dim, radius, c_far, mu0)
    out[dim * i] = mu0 * soa[3, i] + ax + bx
    out[dim * i + 1] = mu0 * soa[4, i] + ay + by
    if dim == 3:
        out[dim * i + 2] = mu0 * soa[5, i] + az + bz


@njit(cache=True, error_model="numpy", parallel=True)
def rpy_velocities(positions, forces, n, dim, eta, radius, out):
    """Write the velocities ``out = M(positions) forces`` (flat, interleaved).

    ``positions`` [length], ``forces`` [force] and ``out`` [length/time] are
    (n*dim,) arrays; ``eta`` is the viscosity, ``radius`` the bead radius
    ``a_b = d/2``. RPY tensor of the module docstring, O(n^2), parallel over
    the receiving bead (serial below ``PARALLEL_MIN_BEADS``). ``out`` must not
    alias ``forces`` or ``positions``.
    """
    soa = np.empty((6, n))
    beads_soa(positions, forces, n, dim, soa)
    mu0 = 1.0 / (6.0 * math.pi * eta * radius)
    c_far = 1.0 / (8.0 * math.pi * eta)
    if n < PARALLEL_MIN_BEADS:
        for i in range(n):
            _bead_velocity(i, soa, n, dim, radius, c_far, mu0, out)
    else:
        for i in prange(n):
            _bead_velocity(i, soa, n, dim, radius, c_far, mu0, out)


@njit(cache=True, error_model="numpy")
def rpy_velocities_serial(positions, forces, n, dim, eta, radius, out):
    """:func:`rpy_velocities` on one thread (same arithmetic, bead by bead).

    The product the right-hand side uses (module docstring, "Threads").
    """
    soa = np.empty((6, n))
    beads_soa(positions, forces, n, dim, soa)
    mu0 = 1.0 / (6.0 * math.pi * eta * radius)
    c_far = 1.0 / (8.0 * math.pi * eta)
    for i in range(n):
        _bead_velocity(i, soa, n, dim, radius, c_far, mu0, out)


@njit(cache=True, error_model="numpy", fastmath=_FASTMATH)
def _block_row_sum(i, lo, hi, soa, dim, radius, c_far, mu0, acc):
    """Add ``sum_{lo <= j < hi} M_ij`` for bead ``i`` to ``acc`` (xx, yy, zz, xy, xz, yz)."""
    xi = soa[0, i]
    yi = soa[1, i]
    zi = soa[2, i]
    two_a = 2.0 * radius
    a2 = radius * radius
    near_rr = mu0 * 3.0 / (32.0 * radius)
    near_lin = mu0 * 9.0 / (32.0 * radius)
    iso = 0.0
    sxx = 0.0
    syy = 0.0
    szz = 0.0
    sxy = 0.0
    sxz = 0.0
    syz = 0.0
    for j in range(lo, hi):
        dx = xi - soa[0, j]
        dy = yi - soa[1, j]
        dz = zi - soa[2, j]
        r2 = dx * dx + dy * dy + dz * dz
        inv_r = 1.0 / np.sqrt(r2)
        r = r2 * inv_r
        s = a2 * inv_r * inv_r
        far = r >= two_a
        c_iso = c_far * inv_r * (1.0 + (2.0 / 3.0) * s) if far else mu0 - near_lin * r
        c_rr = c_far * inv_r * inv_r * inv_r * (1.0 - 2.0 * s) if far else near_rr * inv_r
        iso += c_iso
        sxx += c_rr * dx * dx
        syy += c_rr * dy * dy
        szz += c_rr * dz * dz
        sxy += c_rr * dx * dy
        sxz += c_rr * dx * dz
        syz += c_rr * dy * dz
    acc[0] += iso + sxx
    acc[1] += iso + syy
    acc[2] += iso + szz
    acc[3] += sxy
    acc[4] += sxz
    acc[5] += syz


@njit(cache=True, error_model="numpy")
def _bead_row_sum(i, soa, n, dim, radius, c_far, mu0, out):
    acc = np.zeros(6)
    acc[0] = mu0
    acc[1] = mu0
    acc[2] = mu0
    _block_row_sum(i, 0, i, soa, dim, radius, c_far, mu0, acc)
    _block_row_sum(i, i + 1, n, soa, dim, radius, c_far, mu0, acc)
    out[i, 0, 0] = acc[0]
    out[i, 1, 1] = acc[1]
    out[i, 0, 1] = acc[3]
    out[i, 1, 0] = acc[3]
    if dim == 3:
        out[i, 2, 2] = acc[2]
        out[i, 0, 2] = acc[4]
        out[i, 2, 0] = acc[4]
        out[i, 1, 2] = acc[5]
        out[i, 2, 1] = acc[5]


@njit(cache=True, error_model="numpy")
def rpy_block_row_sums(positions, n, dim, eta, radius, out):
    """Write ``out[i] = sum_j M_ij`` (n, dim, dim): each bead's velocity per unit uniform force.

    Why: every block ``M_ij`` of the RPY tensor is symmetric positive definite
    (``c_iso > 0`` and ``c_iso + c_rr r^2 > 0`` in both branches), so for any
    forces ``(f_i - f_j) . M_ij (f_i - f_j) >= 0`` and, summed over pairs,
    ``f . M f <= f . D f`` with ``D = blockdiag(out)``: the block-diagonal
    ``D`` dominates ``M`` (all eigenvalues of ``D^-1 M`` lie in (0, 1]), with
    equality for uniform forcing. It is the local mobility that a smooth,
    long-wave force distribution feels (slender-body-like: larger along the
    filament than across it), and it is what :mod:`filsim.integrate.wmethod`
    puts in its approximate Jacobian. O(n^2), one thread (module docstring).
    """
    soa = np.empty((6, n))
    zero = np.zeros(n * dim)
    beads_soa(positions, zero, n, dim, soa)
    mu0 = 1.0 / (6.0 * math.pi * eta * radius)
    c_far = 1.0 / (8.0 * math.pi * eta)
    for i in range(n):
        _bead_row_sum(i, soa, n, dim, radius, c_far, mu0, out)
