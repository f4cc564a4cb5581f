"""The phase diagram's grid and the scenes of its robustness runs.

Figure 2A is drawn over table I's ranges of mubar and sigma. Its mubar
values are table II's rows (so the cells of the cycle stage are grid points
too) and the range's ends, with log-spaced values filling every gap wider
than a given number of decades (:func:`fill_log_grid`).

Every grid point is run several times, each time with one thing changed
that should not change the phase (:func:`variant_scene`): the number of
beads (``d/a`` kept, :meth:`filsim.scene.Scene.at_resolution`), the
integrator tolerance, the initial perturbation, the run length. The run
length needs no run of its own: the base run goes on for ``long_factor``
times the periods, its first ``periods`` periods give the base label (they
are bit for bit those of a run of that length, the integrator being
deterministic and blind to where the run stops) and all of them the label of
the long run.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from ..scene import Scene

# The names of the labels that do not come from a variant of the config: the base
# run's first `periods` periods, and the whole of it (`long_factor` x `periods`).
BASE = "base"
LONG = "long"
# keys a variant may hold besides scene overrides
VARIANT_KEYS = ("n_beads", "tol_factor", "set")


def fill_log_grid(
    required: Iterable[float], start: float, stop: float, max_step: float
) -> list[float]:
    """``required`` values, ``start`` and ``stop``, and log-spaced values filling the gaps.

    Every gap between neighbours wider than ``max_step`` decades is split
    into the fewest equal steps (in log mubar) that are at most ``max_step``
    wide; the fillers are rounded to 3 significant digits (file-name labels
    stay short). A required value outside [start, stop] widens the range
    (the grid's cells are always points). Returns the sorted values.
    """
    start, stop, max_step = float(start), float(stop), float(max_step)
    if not (0 < start < stop):
        raise ValueError(f"need 0 < start < stop, got start = {start}, stop = {stop}")
    if not max_step > 0:
        raise ValueError(f"max_step = {max_step}: must be > 0 (decades)")
    values = sorted({float(v) for v in required} | {start, stop})
    if values[0] <= 0:
        raise ValueError(f"required value {values[0]}: must be > 0")
    out = [values[0]]
    for lo, hi in zip(values[:-1], values[1:], strict=True):
        pieces = math.ceil(math.log10(hi / lo) / max_step - 1e-9)
        for k in range(1, pieces):
            out.append(float(f"{lo * (hi / lo) ** (k / pieces):.3g}"))
        out.append(hi)
    return out


def log_values(start: float, stop: float, num: int) -> list[float]:
    """``num`` log-spaced values from ``start`` to ``stop``, each rounded to the fewest
    significant digits (at least 3) that keep every value within 5 % of a step of the
    exact one (so the steps stay even to 10 %, and the values distinct)."""
    raw = np.geomspace(float(start), float(stop), int(num))
    step = math.log(float(stop) / float(start)) / max(int(num) - 1, 1)
    for digits in range(3, 16):
        values = np.array([float(f"{v:.{digits}g}") for v in raw])
        if np.max(np.abs(np.log(values / raw))) <= 0.05 * step:
            return [float(v) for v in values]
    return [float(v) for v in raw]


def max_log_step(values: Iterable[float]) -> float:
    """Widest gap between neighbouring values, in decades."""
    v = np.sort(np.asarray(list(values), dtype=float))
    return float(np.max(np.diff(np.log10(v)))) if v.size > 1 else 0.0


def variant_names(spec: Mapping[str, Any]) -> list[str]:
    """Every label name of the phase grid: base, long (if ``long_factor`` > 1), the variants."""
    names = [BASE]
    if int(spec.get("long_factor", 1)) > 1:
        names.append(LONG)
    for name in spec.get("variants", {}) or {}:
        if name in (BASE, LONG):
            raise ValueError(f"phase_grid.variants: {name!r} is reserved (base and long)")
        names.append(name)
    return names


def base_scene(scene: Mapping[str, Any] | None, spec: Mapping[str, Any]) -> Scene:
    """The config's base scene with the phase grid's integrator laid over it."""
    base = Scene.from_dict(dict(scene or {}))
    overrides = {f"integrator.{k}": v for k, v in (spec.get("integrator") or {}).items()}
    return base.replace(overrides) if overrides else base


def variant_scene(base: Scene, variant: Mapping[str, Any]) -> Scene:
    """``base`` with what the variant changes: ``n_beads`` (d/a kept), ``tol_factor``
    (rtol and atol times it), ``set`` (dotted scene overrides, e.g.
    ``initial.perturbation.noise``)."""
    unknown = set(variant) - set(VARIANT_KEYS)
    if unknown:
        raise ValueError(f"variant keys {sorted(unknown)}: allowed {list(VARIANT_KEYS)}")
    scene = base
    if variant.get("n_beads") is not None:
        scene = scene.at_resolution(int(variant["n_beads"]))
    if variant.get("tol_factor") is not None:
        factor = float(variant["tol_factor"])
        # 12 digits: 1e-5 x 0.1 is 1e-6, not 1.0000000000000002e-06, in files and tables
        scene = scene.replace(
            {
                "integrator.rtol": float(f"{scene.integrator.rtol * factor:.12g}"),
                "integrator.atol": float(f"{scene.integrator.atol * factor:.12g}"),
            }
        )
    if variant.get("set"):
        scene = scene.replace(dict(variant["set"]))
    return scene


def phase_run_scene(
    scene: Mapping[str, Any] | None,
    spec: Mapping[str, Any],
    variant: str,
    *,
    mubar: float,
    sigma: float,
) -> Scene:
    """The scene of one run of the phase grid at (mubar, sigma).

    ``variant`` is :data:`BASE` (run ``long_factor * periods`` periods: the
    base and long labels both read it) or a key of ``spec['variants']``
    (``periods`` periods). :data:`LONG` has no run of its own.
    """
    base = base_scene(scene, spec)
    periods = int(spec["periods"])
    if variant == BASE:
        return base.at_point(mubar, sigma, periods * int(spec.get("long_factor", 1)))
    if variant == LONG:
        raise ValueError("the long label reads the base run; it has no run of its own")
    variants = spec.get("variants", {}) or {}
    if variant not in variants:
        raise ValueError(f"phase_grid.variants has no {variant!r}; known: {sorted(variants)}")
    return variant_scene(base.at_point(mubar, sigma, periods), variants[variant])


def label_source(spec: Mapping[str, Any], variant: str) -> tuple[str, int | None]:
    """``(run variant, periods judged)`` of a label: base and long read the base run
    (base its first ``periods`` periods), every other variant its own run (all of it)."""
    if variant == BASE:
        return BASE, int(spec["periods"])
    if variant == LONG:
        return BASE, None
    return variant, None


def label_point_to_files(run_paths, runs, label_sources, phases, labels, base):
    """Label one grid point from its run files and write the labels (``labels``) and the
    base run's label alone (``base``), with the Lyapunov estimate for the base run only.

    ``run_paths``: one file per name in ``runs``; ``label_sources``: ``(label, run,
    periods judged)`` per label (:func:`label_source`); ``phases``: the classification
    settings (:func:`filsim.dynamics.phase_files.classify_point_to_file`).
    """
    from .phase_files import classify_point_to_file

    path_of = dict(zip(runs, run_paths, strict=True))
    sources = [(name, path_of[run], periods) for name, run, periods in label_sources]
    return classify_point_to_file(sources, phases, labels, lyapunov_for=(BASE,), base_output=base)
