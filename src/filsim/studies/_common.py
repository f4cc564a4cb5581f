"""What the studies share: the reference solutions, the warm start, the files' attributes."""

from __future__ import annotations

import numpy as np
import xarray as xr

from ..initial import initial_positions
from ..scene import Scene
from ..simulate import simulate

REFERENCE_METHOD = "rodas4"
REFERENCE_TOL = 1e-11
# Non-local drag: the W-method stays third order with an approximate Jacobian,
# whereas rodas4 would lose its order (it assumes the exact one).
NONLOCAL_REFERENCE_METHOD = "ros34pw2"


def reference_method(scene: Scene) -> str:
    """The method of the tight reference run for ``scene`` (depends on its drag)."""
    return NONLOCAL_REFERENCE_METHOD if scene.fluid.drag == "rotne_prager" else REFERENCE_METHOD


def buckled_state(scene: Scene, warm_periods: int) -> np.ndarray:
    """State (N, dim) at a period end after ``warm_periods`` tight-tolerance periods."""
    if warm_periods == 0:
        return initial_positions(scene)
    warm = scene.replace(
        {
            "record.periods": warm_periods,
            "record.observables": [],
            "integrator.method": reference_method(scene),
            "integrator.rtol": 1e-9,
            "integrator.atol": 1e-9,
        }
    )
    return simulate(warm, initial_positions(scene)).strobe_positions[-1]


STUDY_SUMMARIES = {
    "work_precision": "Error against wall time per period for every integrator and tolerance, "
    "on the cases of the study, with the integrators' counters.",
    "spatial": "Theta, errors and cost per period against the number of beads N, per "
    "integrator, at one tolerance.",
    "stiffness": "Steps and wall time per period against mubar, per integrator, at one tolerance.",
    "profile": "CPU time of one period split by kernel: each kernel a step calls timed alone, "
    "its calls per period, and the rest of the step (step control).",
}

# long names of the studies' coordinates
COORDINATES = {
    "case": "benchmark case",
    "method": "integrator",
    "tol": "rtol = atol",
    "component": "kernel of an implicit step",
    "mubar": "elasto-viscous number mubar",
    "n_beads": "number of beads N",
    "drag": "drag model",
    "reference_method": "integrator of the reference solution",
    "warm_periods": "periods integrated before the measured one",
}


def _complete(ds: xr.Dataset) -> xr.Dataset:
    from ..io import complete_cf

    return complete_cf(ds, COORDINATES)


def _bench_attrs(scenes: dict[str, Scene], repeats: int, budget_s: float, study: str):
    from ..io import file_attrs, netcdf_attrs, scene_attrs

    first = next(iter(scenes.values()))
    attrs = file_attrs(f"filsim benchmark: {study.replace('_', '-')} study", STUDY_SUMMARIES[study])
    attrs.update({f"base.{k}": v for k, v in scene_attrs(first).items() if k != "scene_yaml"})
    attrs.update(
        {
            "reference_method": (
                f"{REFERENCE_METHOD} (local drag), {NONLOCAL_REFERENCE_METHOD} (rotne_prager)"
            ),
            "reference_tol": REFERENCE_TOL,
            "repeats": repeats,
            "budget_s": budget_s,
        }
    )
    return netcdf_attrs(attrs)
