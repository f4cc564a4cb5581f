"""What the tracer advection costs: step controllers and threads on one state.

:func:`run_bench` spins the filament up as the study does, seeds its
tracers, advects them ``warm_periods`` periods (to a state where tracers
are spread and the filament buckled), and from that one state advects
``periods`` periods once per case of ``cases`` (controller, substep fraction,
threads). Per case it records tracer steps, rejections, sub-steps, velocity
evaluations, tracer-bead pairs, filament steps, wall time and the time
spent in the velocity; and separately the throughput of repeated velocity
evaluations of one state with the serial and the threaded kernel, the two
interleaved so that they share the machine's load.

Trajectories are not compared between cases: in the complex phase a
different step sequence changes the filament's state at its tolerance, and
one period amplifies that to 1e-3 of the tracers' positions (the accuracy
of the step control is tested on a non-chaotic case in the test suite).
"""

from __future__ import annotations

import csv
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from ..scene import Scene
from . import advection, velocity
from .study import _timed_velocity, mixing_scene, mixing_spec, spin_up

BENCH_DEFAULTS: dict[str, Any] = {
    "periods": 2,
    "warm_periods": 2,
    "velocity_repeats": 20,
    "cases": [
        {"controller": "standard", "substep_fraction": 0.0, "threads": 1},
        {"controller": "predictive", "substep_fraction": 0.0, "threads": 1},
        {"controller": "standard", "substep_fraction": 0.01, "threads": 1},
        {"controller": "predictive", "substep_fraction": 0.01, "threads": 1},
        {"controller": "predictive", "substep_fraction": 0.01, "threads": 2},
    ],
}
CASE_KEYS = ("controller", "substep_fraction", "threads")
BENCH_VARIABLES = {
    # name: (long_name, dimension; filsim.io.quantity)
    "controller": ("step-size controller", "1"),
    "substep_fraction": ("fraction of tracers per step that may be sub-stepped", "1"),
    "threads": ("numba threads of the velocity", "1"),
    "n_steps": ("accepted tracer steps", "1"),
    "n_rejected": ("rejected tracer steps", "1"),
    "n_substeps": ("accepted sub-steps of sub-stepped tracers", "1"),
    "n_subrejected": ("rejected sub-steps", "1"),
    "n_substepped": ("tracer-steps sub-stepped", "1"),
    "n_velocity": ("velocity evaluations", "1"),
    "n_pairs": ("tracer-bead pairs evaluated", "1"),
    "filament_n_steps": ("filament integrator steps", "1"),
    "filament_n_rejected": ("rejected filament integrator steps", "1"),
    "wall_time_s": ("wall time of the advection", "s"),
    "velocity_time_s": ("wall time in the velocity evaluations", "s"),
    "pairs_per_period": ("tracer-bead pairs per period", "1"),
    "steps_per_period": ("accepted tracer steps per period", "1"),
    "rejected_per_period": ("rejected tracer steps per period", "1"),
    "substeps_per_period": ("sub-steps per period", "1"),
    "subrejected_per_period": ("rejected sub-steps per period", "1"),
    "wall_time_per_period_s": ("wall time per period", "s"),
    "pairs_per_s": ("tracer-bead pairs per second of advection", "1/s"),
    "velocity_pairs_per_s": ("tracer-bead pairs per second in the velocity", "1/s"),
    "velocity_time_share": ("share of the wall time in the velocity", "1"),
}
FIELDS = ("n_steps", "n_rejected", "n_substeps", "n_subrejected", "n_substepped", "n_velocity",
          "n_pairs", "filament_n_steps", "filament_n_rejected")  # fmt: skip


def bench_spec(section: Mapping[str, Any] | None) -> dict[str, Any]:
    """The bench's settings: the study's run keys and ``bench`` of the ``tracers:`` section."""
    section = dict(section or {})
    bench = dict(BENCH_DEFAULTS)
    bench.update(section.pop("bench", None) or {})
    unknown = sorted(set(bench) - set(BENCH_DEFAULTS))
    if unknown:
        raise ValueError(f"tracers.bench.{unknown[0]}: unknown key")
    for case in bench["cases"]:
        bad = sorted(set(case) - set(CASE_KEYS))
        if bad:
            raise ValueError(f"tracers.bench.cases: unknown key {bad[0]!r}")
    study = mixing_spec(section)
    keys = ("mubar", "sigma", "initial", "spin_up_periods", "n_rings", "per_ring", "r_min",
            "r_max", "offset", "rtol", "atol", "norm")  # fmt: skip
    out = {key: study[key] for key in keys}
    out.update(bench)
    out["cases"] = [
        {"controller": c.get("controller", "predictive"),
         "substep_fraction": float(c.get("substep_fraction", 0.0)),
         "threads": int(c.get("threads", 1))}
        for c in bench["cases"]
    ]  # fmt: skip
    return out


def _velocity_rates(scene, fil, points, repeats, threads) -> dict[str, float]:
    """Median and best pairs/s of repeated evaluations, serial and threaded, interleaved."""
    import numba

    n_pairs = points.shape[0] * scene.filament.n_beads
    old = numba.get_num_threads()
    numba.set_num_threads(max(1, min(int(threads), numba.config.NUMBA_NUM_THREADS)))
    times: dict[bool, list[float]] = {False: [], True: []}
    try:
        for par in (False, True):
            velocity.velocity_field(scene, fil, points, 0.0, parallel=par)  # compiled, warm
        for _ in range(int(repeats)):
            for par in (False, True):
                start = time.perf_counter()
                velocity.velocity_field(scene, fil, points, 0.0, parallel=par)
                times[par].append(time.perf_counter() - start)
    finally:
        numba.set_num_threads(old)
    out = {"velocity_threads": float(threads)}
    for par, name in ((False, "serial"), (True, "threaded")):
        t = np.array(times[par])
        out[f"velocity_{name}_pairs_per_s"] = n_pairs / float(np.median(t))
        out[f"velocity_{name}_pairs_per_s_best"] = n_pairs / float(t.min())
    return out


def run_bench(
    scene: Scene | Mapping[str, Any],
    spec: Mapping[str, Any],
    progress: Callable[[str], None] | None = None,
) -> xr.Dataset:
    """Run the cases of ``spec`` (:func:`bench_spec`) from one state; Dataset over ``case``."""
    import numba

    from ..io import file_attrs, index_coordinate, netcdf_attrs, quantity, scene_attrs

    say = progress or (lambda msg: None)
    spec = dict(spec)
    scene = Scene.from_dict(mixing_scene(scene, spec))
    period = scene.derived().period
    spin, _ = spin_up(scene, int(spec["spin_up_periods"]), spec["initial"])
    fil = spin[-1]
    points, _ = advection.seed_rings(
        advection.filament_midpoint(fil), int(spec["n_rings"]), int(spec["per_ring"]),
        float(spec["r_min"]), float(spec["r_max"]), float(spec["offset"]),
    )  # fmt: skip
    t0 = 0.0
    if int(spec["warm_periods"]):
        t0 = int(spec["warm_periods"]) * period
        warm = advection.advect(
            scene, fil, points, 0.0, t0, float(spec["rtol"]), float(spec["atol"]),
            norm=spec["norm"], substep_fraction=0.01,
        )  # fmt: skip
        fil, points = warm.filament_positions[-1], warm.tracer_positions[-1]
    t1 = t0 + int(spec["periods"]) * period
    n_beads = scene.filament.n_beads
    say(f"tracer bench: {points.shape[0]} tracers x {n_beads} beads from t = {t0:.4g}")
    old = numba.get_num_threads()
    rows = []
    for case in spec["cases"]:
        threads = max(1, min(int(case["threads"]), numba.config.NUMBA_NUM_THREADS))
        numba.set_num_threads(threads)
        try:
            with _timed_velocity() as clock:
                res = advection.advect(
                    scene, fil, points, t0, t1, float(spec["rtol"]), float(spec["atol"]),
                    norm=spec["norm"], controller=case["controller"],
                    substep_fraction=case["substep_fraction"], parallel=threads > 1,
                )  # fmt: skip
        finally:
            numba.set_num_threads(old)
        row = {key: res.counters[key] for key in FIELDS}
        row.update(wall_time_s=res.wall_time_s, velocity_time_s=clock["s"], threads=threads)
        rows.append(row)
        say(
            f"{case['controller']}, substep_fraction {case['substep_fraction']:g}, "
            f"{threads} thread(s): {res.wall_time_s:.3g} s, {row['n_steps']} steps "
            f"({row['n_rejected']} rejected), {row['n_substeps']} sub-steps, "
            f"{row['n_pairs']:.3g} pairs"
        )
    rates = _velocity_rates(scene, fil, points, spec["velocity_repeats"], 2)
    n_per = float(spec["periods"])
    data = {
        "controller": (("case",), np.array([c["controller"] for c in spec["cases"]], dtype=str)),
        "substep_fraction": (("case",), np.array([c["substep_fraction"] for c in spec["cases"]])),
        "threads": (("case",), np.array([r["threads"] for r in rows])),
    }
    for key in (*FIELDS, "wall_time_s", "velocity_time_s"):
        data[key] = (("case",), np.array([r[key] for r in rows], dtype=float))
    ds = xr.Dataset(data, coords={"case": np.arange(len(rows))})
    ds["pairs_per_period"] = ds["n_pairs"] / n_per
    ds["steps_per_period"] = ds["n_steps"] / n_per
    ds["rejected_per_period"] = ds["n_rejected"] / n_per
    ds["substeps_per_period"] = ds["n_substeps"] / n_per
    ds["subrejected_per_period"] = ds["n_subrejected"] / n_per
    ds["wall_time_per_period_s"] = ds["wall_time_s"] / n_per
    ds["pairs_per_s"] = ds["n_pairs"] / ds["wall_time_s"]
    ds["velocity_pairs_per_s"] = ds["n_pairs"] / ds["velocity_time_s"]
    ds["velocity_time_share"] = ds["velocity_time_s"] / ds["wall_time_s"]
    for name in ds.data_vars:
        ds[name].attrs.update(quantity(*BENCH_VARIABLES.get(name, (name.replace("_", " "), "1"))))
        ds[name].attrs["coverage_content_type"] = "modelResult"
    ds["case"].attrs.update(index_coordinate("case index"))
    attrs = file_attrs(
        "filsim: cost of the tracer advection",
        "Steps, rejections, sub-steps, tracer-bead pairs and wall time per period of the "
        "mixing study's advection per step controller, substep fraction and thread count, "
        "all from one state; and the throughput of repeated velocity evaluations.",
    )
    attrs.update(scene_attrs(scene))
    for key, value in spec.items():
        if key != "cases":
            attrs[f"bench.{key}"] = value
    attrs.update(rates)
    attrs["bench.start_time"] = t0
    attrs["n_tracers"] = points.shape[0]
    attrs["load_average_1min"] = _load_average()
    ds.attrs.update(netcdf_attrs(attrs))
    return ds


def _load_average() -> float:
    try:
        import os

        return float(os.getloadavg()[0])
    except (OSError, AttributeError):
        return float("nan")


COLUMNS = (
    "controller",
    "substep_fraction",
    "threads",
    "steps_per_period",
    "rejected_per_period",
    "substeps_per_period",
    "subrejected_per_period",
    "pairs_per_period",
    "wall_time_per_period_s",
    "pairs_per_s",
    "velocity_pairs_per_s",
    "velocity_time_share",
)


def write_bench_csv(ds: xr.Dataset, path: str | Path) -> Path:
    """One row per case (:data:`COLUMNS`), then the velocity throughput and the load as comments."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "w", newline="") as stream:
        stream.write(
            f"# tracer advection cost, {int(ds.attrs['n_tracers'])} tracers x "
            f"{int(ds.attrs['filament.n_beads'])} beads, {ds.attrs['bench.periods']} period(s) "
            f"per case; load average {ds.attrs['load_average_1min']:.2f} on the machine; "
            f"velocity alone: serial {ds.attrs['velocity_serial_pairs_per_s']:.3g} pairs/s, "
            f"threaded ({int(ds.attrs['velocity_threads'])}) "
            f"{ds.attrs['velocity_threaded_pairs_per_s']:.3g} pairs/s (medians)\n"
        )
        writer = csv.writer(stream)
        writer.writerow(COLUMNS)
        for k in range(ds.sizes["case"]):
            row = []
            for name in COLUMNS:
                value = ds[name].values[k]
                row.append(f"{value:.4g}" if isinstance(value, float | np.floating) else value)
            writer.writerow(row)
    tmp.replace(path)
    return path
