"""The straight filament as a fixed point of the period map, and its Floquet multipliers.

In the shear ``U0 = S sin(omega t) y x_hat`` a straight filament stays straight:
its orientation ``psi`` obeys ``d(cot psi)/dt = S sin(omega t)``, which returns
after a period, so the straight chain is a fixed point of the period map at every
orientation. The fixed points form a family, and the family's tangent ``dz/dpsi``
(the unit vector of ``psi_0`` in :class:`~filsim.orbits.maps.ShapeMap`'s unknowns)
has multiplier 1 at every ``psi``. The other multipliers depend on ``psi``.

- Aligned with the flow (``psi = 0``), no bond is ever stretched or compressed,
  since the rate of strain along the chain is ``S sin(omega t) t_x t_y = 0``.
- At other orientations the chain is compressed for part of each period, and above
  the buckling threshold its bending modes grow.

So the family is stable only where every orientation is; :func:`straight_multipliers`
measures this at chosen orientations.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .shooting import floquet_multipliers

# |P(z) - z| / |z| above which the straight state is not held over one period: round-off
# on the exact straight chain, grown by a strongly unstable bending mode, then bends it
# visibly, and its multipliers are no longer those of the straight state
HELD_RESIDUAL = 1e-6


@dataclass
class StraightPoint:
    """The straight fixed point at one orientation.

    ``psi`` [rad, from the flow direction x]; ``state``: its ``z``; ``residual``:
    ``|P(z) - z| / |z|`` after one period; ``multipliers``: the leading Floquet
    multipliers by decreasing modulus; ``family``: the index of the family's
    multiplier (the one closest to 1); ``leading``: the largest modulus among the
    others; ``held``: ``residual <=`` :data:`HELD_RESIDUAL`, so that the
    multipliers are the straight state's.
    """

    psi: float
    state: np.ndarray
    residual: float
    multipliers: np.ndarray
    family: int
    leading: float
    held: bool

    @property
    def stable(self) -> bool:
        """Every multiplier but the family's inside the unit circle, and the state held."""
        return self.held and self.leading < 1.0


def straight_state(fmap, psi: float) -> np.ndarray:
    """``z`` of the straight chain at rest length with orientation ``psi`` [rad]."""
    n = fmap.n_beads
    return np.concatenate([np.zeros(n - 2), np.ones(n - 1), [float(psi)]])


def straight_fixed_point(fmap, psi: float, tol: float = 1e-11, max_iter: int = 50):
    """The straight fixed point at orientation ``psi`` [rad]: ``z`` and its iterations.

    Along the chain the springs stretch and relax over a period, so away from ``psi = 0``
    the bonds of the fixed point are not at rest length. Their profile is found by
    iterating the period map on the bond lengths alone, with the turning angles kept at
    zero (the straight line is invariant, so any bend is round-off) and the orientation
    kept at ``psi``. The stretching modes contract within a period, so a few iterations
    reach ``tol`` (relative change of ``z``)."""
    n = fmap.n_beads
    bonds = slice(n - 2, 2 * n - 3)
    z = straight_state(fmap, psi)
    for k in range(1, int(max_iter) + 1):
        new = z.copy()
        new[bonds] = fmap.step(z, 1)[bonds]
        change = np.linalg.norm(new - z) / np.linalg.norm(z)
        z = new
        if change <= tol:
            return z, k
    return z, int(max_iter)


def straight_multipliers(fmap, orientations, n_eig: int = 6) -> list[StraightPoint]:
    """The straight fixed point's multipliers at each of ``orientations`` [rad].

    ``fmap``: a :class:`~filsim.orbits.maps.ShapeMap` with one step per period (its
    tolerance sets the multipliers' accuracy); ``n_eig``: multipliers per orientation
    (Arnoldi on the map's Jacobian-vector products).
    """
    if getattr(fmap, "steps_per_period", 1) != 1:
        raise ValueError("`fmap` must have steps_per_period = 1 (the period map)")
    psis = np.atleast_1d(np.asarray(orientations, dtype=np.float64))
    if psis.size == 0 or not np.all(np.isfinite(psis)):
        raise ValueError(f"`orientations` must be finite angles, got {orientations!r}")
    if int(n_eig) < 2:
        raise ValueError(f"`n_eig` must be at least 2 (the family's and one more), got {n_eig}")
    points = []
    for psi in psis:
        # anchors of another orientation are of no use to this one
        fmap.book.clear()
        z, _ = straight_fixed_point(fmap, psi)
        residual = float(np.linalg.norm(fmap.step(z, 1) - z) / np.linalg.norm(z))
        mult = floquet_multipliers(fmap, [z], [1], n_eig=int(n_eig))
        family = int(np.argmin(np.abs(mult - 1.0)))
        others = np.delete(np.abs(mult), family)
        points.append(
            StraightPoint(
                psi=float(psi),
                state=z,
                residual=residual,
                multipliers=mult,
                family=family,
                leading=float(others.max()),
                held=residual <= HELD_RESIDUAL,
            )
        )
    return points
