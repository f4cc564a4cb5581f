"""Phases of run files: one verdict per grid point, and the grid's table (fig. 2A data)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from ..io import (
    complete_cf,
    file_attrs,
    grid_point,
    quantity,
    read_run,
    scene_from_dataset,
    write_dataset,
)
from .lyapunov import filament_lyapunov
from .phases import PhaseResult, classify, phase_dataset

# Settings of a run's classification: the workflow's `phases` section, whose schema
# states the same defaults (a test checks that the two agree).
PHASE_DEFAULTS: dict[str, Any] = {
    "transient": 200,
    "tol": 1.0e-2,
    "max_period": 64,
    "straight_tol": 1.0e-2,
    "lyapunov_periods": 0,
    "lyapunov_eps": 1.0e-3,
}


def classify_run(
    run_path: str | Path, params: dict[str, Any], periods: int | None = None
) -> tuple[PhaseResult, dict[str, Any]]:
    """The phase of one run and the run's point and settings (see :func:`classify_run_to_file`)."""
    params = PHASE_DEFAULTS | dict(params)
    run = read_run(run_path)
    completed = int(run.sizes["strobe"] - 1)
    if periods is not None:
        if not 0 < int(periods) <= completed:
            raise ValueError(f"{run_path}: periods = {periods}, the run has {completed}")
        run = run.isel(strobe=slice(0, int(periods) + 1))
    lyapunov = None
    n_lyap = int(params["lyapunov_periods"])
    if n_lyap > 0:
        scene = scene_from_dataset(run)
        last = np.asarray(run["position"].isel(strobe=-1).values)
        lyapunov = filament_lyapunov(
            scene,
            last,
            n_steps=n_lyap,
            eps=float(params["lyapunov_eps"]),
            rng=np.random.default_rng(0),
        )
    result = classify(
        run,
        transient=int(params["transient"]),
        tol=float(params["tol"]),
        max_period=int(params["max_period"]),
        straight_tol=float(params["straight_tol"]),
        lyapunov=lyapunov,
    )
    mubar, sigma = grid_point(run)
    point = {
        "filament.mubar": mubar,
        "flow.sigma": sigma,
        "run_file": str(run_path),
        "run_periods": int(run.sizes["strobe"] - 1),
        "run_periods_completed": completed,
        "run_wall_time_s": float(run.attrs["wall_time_s"]),
        "run_n_beads": int(run.attrs["filament.n_beads"]),
        "run_method": str(run.attrs["integrator.method"]),
        "run_rtol": float(run.attrs["integrator.rtol"]),
        "run_noise": float(run.attrs["initial.perturbation.noise"]),
        "run_seed": int(run.attrs["initial.perturbation.seed"]),
    }
    return result, point


def classify_run_to_file(
    run_path: str | Path,
    params: dict[str, Any],
    output: str | Path,
    *,
    periods: int | None = None,
) -> None:
    """Classify one run into the paper's phases and write the verdict with its evidence.

    ``params``: the keys of :data:`PHASE_DEFAULTS` (the workflow's ``phases``
    section); one left out takes its default there. ``lyapunov_periods`` 0
    skips the Lyapunov exponent; otherwise it is estimated over that many
    periods from the run's last state judged, with a perturbation of norm
    ``lyapunov_eps`` [length]. ``periods``: judge only the run's first
    ``periods`` periods (all if None).
    """
    result, point = classify_run(run_path, params, periods)
    write_dataset(phase_dataset(result, point), output)
    print(f"{run_path}: {result.label} period {result.period} residual {result.residual:.3g}")


# a run's settings, kept per run when the runs of one point are stacked
RUN_FIELDS = {
    # attribute: (long_name, units)
    "run_file": ("the run file", "1"),
    "run_periods": ("periods classified", "1"),
    "run_periods_completed": ("periods the run went", "1"),
    "run_wall_time_s": ("wall time of the run", "s"),
    "run_n_beads": ("beads N", "1"),
    "run_method": ("integrator", "1"),
    "run_rtol": ("integrator rtol", "1"),
    "run_noise": ("initial noise / L", "1"),
    "run_seed": ("seed of the initial noise", "1"),
}


def classify_point_to_file(
    sources: list[tuple[str, str | Path, int | None]],
    params: dict[str, Any],
    output: str | Path,
    lyapunov_for: tuple[str, ...] = (),
    base_output: str | Path | None = None,
) -> xr.Dataset:
    """Classify the runs of one grid point and write them stacked along ``variant``.

    ``sources``: ``(name, run file, periods judged or None)`` per label, all
    at one (mubar, sigma); the first is the base run's. ``params`` as
    :func:`classify_run_to_file`; the Lyapunov estimate is made only for the
    labels named in ``lyapunov_for``. Every variable of
    :func:`filsim.dynamics.phases.phase_dataset` gains the ``variant``
    dimension, and the run's settings (:data:`RUN_FIELDS`) are variables
    along it. ``base_output``: where the first label alone goes, as
    :func:`classify_run_to_file` writes it.
    """
    parts, point = [], None
    for k, (name, path, periods) in enumerate(sources):
        settings = dict(params)
        if name not in lyapunov_for:
            settings["lyapunov_periods"] = 0
        result, attrs = classify_run(path, settings, periods)
        here = (attrs["filament.mubar"], attrs["flow.sigma"])
        if point is not None and here != point:
            raise ValueError(f"{path}: mubar, sigma = {here}, the point's other runs {point}")
        point = here
        if k == 0 and base_output is not None:
            write_dataset(phase_dataset(result, attrs | {"variant": name}), base_output)
        part = phase_dataset(result)
        for key, (long_name, units) in RUN_FIELDS.items():
            part[key] = xr.Variable((), attrs[key], quantity(long_name, units))
        parts.append(part)
        print(f"{name}: {path}: {result.label} period {result.period}")
    if point is None:
        raise ValueError("no runs to classify")
    ds = xr.concat(parts, dim="variant", combine_attrs="override")
    ds = ds.assign_coords(variant=[name for name, _, _ in sources])
    complete_cf(ds, {"variant": "the run: base, long, or the variant changed"})
    ds.attrs.update(
        file_attrs(
            "filsim phase labels of one grid point",
            "The dynamical phase of each run of one (sigma, mubar) point of the phase grid, "
            "the base run and its variants (resolution, tolerance, initial noise, run "
            "length), stacked along variant, with each classification's evidence.",
        )
    )
    ds.attrs.update({"filament.mubar": point[0], "flow.sigma": point[1]})
    write_dataset(ds, output)
    return ds
