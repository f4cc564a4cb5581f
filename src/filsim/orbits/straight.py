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
measures this at chosen orientations, and :func:`straight_to_file` at evenly spaced
orientations of one grid cell (the workflow's ``straight`` rule), summed up for
table II by :func:`straight_summary`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from .shooting import floquet_multipliers

# |P(z) - z| / |z| above which the straight state is not held over one period: round-off
# on the exact straight chain, grown by a strongly unstable bending mode, then bends it
# visibly, and its multipliers are no longer those of the straight state
HELD_RESIDUAL = 1e-6
# the stability of a cell's straight fixed point stable at one sampled orientation only
ALIGNED_ONLY = "flow-aligned only"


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
    iterations: int = 0
    cpu_time_s: float = 0.0

    @property
    def stable(self) -> bool:
        """Every multiplier but the family's inside the unit circle, and the state held."""
        return self.held and self.leading < 1.0


# Settings of straight_to_file (the workflow's `cycles.straight`; the schema states the
# same defaults): orientations psi = k pi / orientations, k < orientations (the rotation
# by pi is a symmetry); the map integrated by `method` at rtol = atol = `rtol`
STRAIGHT_DEFAULTS: dict[str, Any] = {
    "orientations": 8,
    "rtol": 1.0e-12,
    "method": "ndf",
    "n_eig": 6,
}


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
        cpu = time.process_time()
        # anchors of another orientation are of no use to this one
        fmap.book.clear()
        z, iterations = straight_fixed_point(fmap, psi)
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
                iterations=iterations,
                cpu_time_s=time.process_time() - cpu,
            )
        )
    return points


def straight_dataset(points: list[StraightPoint], n_beads: int, attrs=None) -> xr.Dataset:
    """The straight fixed point at each orientation of one cell, as a dataset.

    Per orientation (dimension ``orientation``, coordinate ``psi`` [rad]):
    ``residual``, ``held``, ``stable``, ``leading`` (largest modulus but the family's),
    ``family_multiplier_real/_imag``, ``floquet_real/_imag`` (dimension
    ``multiplier``, by decreasing modulus), ``bond_stretch_max`` (largest ``|l/a - 1|``
    of the fixed point), ``iterations`` and ``cpu_time_s``; attributes ``straight.*``
    count the stable, unstable and not held orientations.
    """
    from ..io import complete_cf, file_attrs

    width = max((pt.multipliers.size for pt in points), default=0)
    mult = np.full((len(points), width), np.nan + 0j)
    for k, pt in enumerate(points):
        mult[k, : pt.multipliers.size] = pt.multipliers
    family = np.array([pt.multipliers[pt.family] for pt in points], dtype=np.complex128)
    bonds = slice(int(n_beads) - 2, 2 * int(n_beads) - 3)
    stretch = [float(np.max(np.abs(pt.state[bonds] - 1.0))) for pt in points]
    ds = xr.Dataset(
        {
            "residual": ("orientation", [pt.residual for pt in points]),
            "held": ("orientation", np.array([pt.held for pt in points], dtype=np.int8)),
            "stable": ("orientation", np.array([pt.stable for pt in points], dtype=np.int8)),
            "leading": ("orientation", [pt.leading for pt in points]),
            "family_multiplier_real": ("orientation", family.real),
            "family_multiplier_imag": ("orientation", family.imag),
            "floquet_real": (("orientation", "multiplier"), mult.real),
            "floquet_imag": (("orientation", "multiplier"), mult.imag),
            "bond_stretch_max": ("orientation", stretch),
            "iterations": ("orientation", np.array([pt.iterations for pt in points], np.int32)),
            "cpu_time_s": ("orientation", [pt.cpu_time_s for pt in points]),
        },
        coords={"psi": ("orientation", [pt.psi for pt in points])},
        attrs=dict(attrs or {}),
    )
    held = ds["held"].values.astype(bool)
    stable = ds["stable"].values.astype(bool)
    ds.attrs.update(
        {
            "straight.n_orientations": len(points),
            "straight.n_stable": int(np.sum(stable)),
            "straight.n_unstable": int(np.sum(held & ~stable)),
            "straight.n_not_held": int(np.sum(~held)),
            "straight.held_residual": HELD_RESIDUAL,
            **file_attrs(
                "filsim straight fixed point of one grid cell",
                "The straight filament, a fixed point of the period map at every orientation "
                "psi, with its Floquet multipliers at evenly spaced orientations; the family's "
                "multiplier (the one closest to 1) is left out of its stability.",
            ),
        }
    )
    units = {"psi": "rad", "cpu_time_s": "s"}
    for name, unit in units.items():
        ds[name].attrs["units"] = unit
    return complete_cf(
        ds,
        {
            "psi": "orientation of the chain from the flow direction x",
            "residual": "relative residual |P(z) - z| / |z| after one period",
            "held": f"residual <= {HELD_RESIDUAL:g}: the multipliers are the straight state's",
            "stable": "held, and every multiplier but the family's inside the unit circle",
            "leading": "largest modulus of the multipliers but the family's",
            "family_multiplier_real": "the family's multiplier (closest to 1), real part",
            "family_multiplier_imag": "the family's multiplier, imaginary part",
            "floquet_real": "Floquet multipliers by decreasing modulus, real part",
            "floquet_imag": "Floquet multipliers, imaginary part",
            "bond_stretch_max": "largest |l/a - 1| of the fixed point's bonds",
            "iterations": "period maps of the bond lengths' fixed-point iteration",
            "cpu_time_s": "CPU time of the orientation",
        },
    )


def straight_to_file(run_file, params: dict[str, Any], output, progress=None) -> xr.Dataset:
    """The straight fixed point of a grid cell (its run's scene), written to ``output``.

    ``params``: :data:`STRAIGHT_DEFAULTS`. The map is the period map with the NDF's
    steps frozen (its tangent the exact derivative), integrated at ``rtol``.
    """
    from ..io import attr_value, read_run, scene_attrs, scene_from_dataset, write_dataset
    from .maps import ShapeMap

    unknown = sorted(set(params) - set(STRAIGHT_DEFAULTS))
    if unknown:
        raise ValueError(
            f"unknown straight settings {unknown}; allowed: {sorted(STRAIGHT_DEFAULTS)}"
        )
    p = STRAIGHT_DEFAULTS | dict(params)
    count = int(p["orientations"])
    if count < 1:
        raise ValueError(f"`orientations` must be at least 1, got {p['orientations']!r}")
    if not float(p["rtol"]) > 0:
        raise ValueError(f"`rtol` must be positive, got {p['rtol']!r}")
    say = progress or (lambda line: None)
    wall = time.perf_counter()
    scene = scene_from_dataset(read_run(run_file)).replace(
        {
            "integrator.rtol": float(p["rtol"]),
            "integrator.atol": float(p["rtol"]),
            "integrator.method": str(p["method"]),
        }
    )
    fmap = ShapeMap(scene, jvp_method="tangent", steps_per_period=1, frozen_steps=True)
    points = []
    for k in range(count):
        (pt,) = straight_multipliers(fmap, [k * np.pi / count], n_eig=int(p["n_eig"]))
        verdict = "stable" if pt.stable else ("unstable" if pt.held else "not held")
        family = abs(pt.multipliers[pt.family])
        say(
            f"psi {pt.psi:.4f}: residual {pt.residual:.1e}, family {family:.8f}, "
            f"leading {pt.leading:.4g}, {verdict} ({pt.cpu_time_s:.1f} s)"
        )
        points.append(pt)
    attrs = scene_attrs(scene)
    attrs.update({f"straight.param.{k}": attr_value(v) for k, v in p.items()})
    attrs["run_file"] = str(run_file)
    attrs["straight.wall_time_s"] = time.perf_counter() - wall
    ds = straight_dataset(points, fmap.n_beads, attrs)
    write_dataset(ds, Path(output))
    return ds


def straight_summary(ds) -> dict[str, Any]:
    """A cell's straight fixed point in words for table II (a dataset of
    :func:`straight_dataset`): ``straight`` (stable and unstable orientations, with the
    leading multipliers), ``stable`` (``yes`` where it is stable at more than one
    orientation, so on an arc of them about the flow direction at least ``pi /
    orientations`` wide, or at one other than the flow's; :data:`ALIGNED_ONLY` where
    only the flow-aligned chain is, whose neighbours within that spacing may not be;
    else ``no``),
    ``residual`` (the smallest of the held orientations'), ``held`` (at some orientation)
    and ``multipliers`` (the flow-aligned chain's, the orientation nearest ``psi = 0``,
    without the family's)."""
    psi = ds["psi"].values
    held = ds["held"].values.astype(bool)
    stable = ds["stable"].values.astype(bool)
    leading = ds["leading"].values
    count = psi.size
    parts = []
    if stable.any():
        parts.append(
            f"stable at {int(stable.sum())} of {count} orientations "
            f"(leading {leading[stable].min():.4g} to {leading[stable].max():.4g})"
        )
    unstable = held & ~stable
    if unstable.any():
        parts.append(
            f"unstable at {int(unstable.sum())} (leading up to {leading[unstable].max():.4g})"
        )
    if (~held).any():
        parts.append(f"not held at {int((~held).sum())}")
    residual = ds["residual"].values[held]
    aligned = int(np.argmin(np.abs(np.angle(np.exp(2j * psi)))))
    verdict = "no"
    if stable.sum() == 1 and stable[aligned]:
        verdict = ALIGNED_ONLY
    elif stable.any():
        verdict = "yes"
    mult = ds["floquet_real"].values[aligned] + 1j * ds["floquet_imag"].values[aligned]
    mult = mult[np.isfinite(mult)]
    family = complex(
        ds["family_multiplier_real"].values[aligned], ds["family_multiplier_imag"].values[aligned]
    )
    if mult.size:
        mult = np.delete(mult, int(np.argmin(np.abs(mult - family))))
    return {
        "multipliers": mult,
        "straight": "; ".join(parts),
        "stable": verdict,
        "residual": float(residual.min()) if residual.size else float("nan"),
        "held": bool(held.any()),
    }
