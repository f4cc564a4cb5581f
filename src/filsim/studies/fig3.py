"""The fig.-3 study: what the trajectory at one grid point lives on, measured into a NetCDF.

:func:`fig3_study_to_file` applies the measures of :mod:`filsim.orbits.attractor` (and
the Lyapunov estimates of :mod:`filsim.dynamics.lyapunov`) to a run and its
continuations; :mod:`filsim.report.fig3` writes ``docs/orbits-fig3.md`` and its figure
from the file. Command line: ``python -m filsim.studies.fig3 RUN [RUN ...] -o OUT.nc``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

import numpy as np

from ..orbits.attractor import (
    _trajectory,
    distances,
    floquet_coordinates,
    leading_floquet,
    real_basis,
    shape_measures,
    straightened,
    tangent_lyapunov,
)
from ..orbits.maps import ShapeMap

FIG3_DEFAULTS: dict[str, Any] = {
    "transient": 200,  # period ends dropped before the measures
    "p_max": 60,  # closest returns for p = 1..p_max
    "orbit_mubar": 1.6199e6,  # where the period-1 orbit of the earlier account is solved
    # (its branch folds at 1.6442e6); the same seed is also solved at the run's mubar
    "orbit_rtol": 1.0e-10,  # the map of the orbit solve and of the Floquet vectors
    "orbit_tol": 1.0e-9,
    "orbit_max_iter": 15,
    "n_eig": 6,
    "eig_tol": 1.0e-6,
    # Lyapunov estimates: [first period end, periods, position perturbation over all
    # beads [length]]; one in the early buckled stretch, the others late, two
    # perturbations and a longer run to show the estimate does not hang on them
    "lyapunov_runs": [
        [300, 100, 1.0e-3],
        [2000, 100, 1.0e-3],
        [2000, 100, 1.0e-4],
        [3000, 300, 1.0e-3],
    ],  # fmt: skip
    "straight_periods": 3,  # map turns of the straightened state before its multipliers
    # the linear exponent along the stored trajectory: [first period end, periods, rtol of
    # the tangent map] (DP at each stored period end, the product renormalised each period)
    "tangent_lyapunov": [1000, 1000, 1.0e-8],
    # the shape inside one period: from these period ends, sampled this many times
    "within_period_starts": [2000, 3000, 4000],
    "within_period_samples": 32,
}


def _stage(work: Path | None, name: str, compute, timings: dict):
    """``compute()`` (a dict of arrays and numbers), kept in ``work/name.npz`` and read
    back from there on a later call (so that a long study resumes)."""
    path = None if work is None else Path(work) / f"{name}.npz"
    if path is not None and path.is_file():
        with np.load(path, allow_pickle=False) as saved:
            got = {k: saved[k] for k in saved.files}
        timings[f"{name}_s"] = float(got.pop("_wall_time_s"))
        return got
    t0 = time.perf_counter()
    got = compute()
    timings[f"{name}_s"] = time.perf_counter() - t0
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(".tmp.npz")
        np.savez(tmp, _wall_time_s=timings[f"{name}_s"], **got)
        tmp.replace(path)
    return got


def fig3_study_to_file(run_paths, params: dict[str, Any], output, progress=print, work=None):
    """Measure what the trajectory of ``run_paths`` (a run and its continuations) lives on.

    Writes a NetCDF with, per period end: the shape measures, the distances to
    the straight filament of its own orientation, to the period-1 orbit solved at
    ``orbit_mubar`` from the trajectory's closest period-1 return, and the
    coordinates in that orbit's leading Floquet directions; the closest returns
    for ``p = 1..p_max`` in the paper's norm and in the map's unknowns; the
    leading multipliers of the straightened late state at the run's mubar and of
    the orbit; and Lyapunov estimates (:func:`filsim.dynamics.lyapunov.filament_lyapunov`)
    with the run's integrator from two period ends. ``work``: a folder where
    each long stage keeps its result, so that a rerun resumes.
    """
    import xarray as xr

    from ..dynamics.lyapunov import filament_lyapunov
    from ..io import attr_value, complete_cf, file_attrs, netcdf_attrs, scene_attrs, write_dataset
    from ..orbits.search import recurrence_seeds
    from ..orbits.shooting import periodic_orbit
    from ..strobe import with_tangent_method

    p = FIG3_DEFAULTS | dict(params)
    say = progress or (lambda line: None)
    positions, scene, run = _trajectory(run_paths)
    mubar = float(scene.filament.mubar)
    fmap_run = ShapeMap(with_tangent_method(scene), jvp_method="fd")
    states = fmap_run.states(positions)
    n_total = states.shape[0]
    kept = np.arange(int(p["transient"]), n_total)
    timings: dict[str, float] = {}

    # ---- the trajectory's own measures and returns --------------------------
    measures = shape_measures(fmap_run, states)
    from ..orbits.search import closest_returns

    p_max = int(p["p_max"])
    curv = fmap_run.curvature(states[kept])
    returns_kappa = closest_returns(curv, p_max)
    returns_state = np.full(p_max, np.nan)
    for q in range(1, p_max + 1):
        d = np.linalg.norm(fmap_run.difference(states[kept][q:], states[kept][:-q]), axis=1)
        returns_state[q - 1] = float(np.min(d / np.linalg.norm(states[kept][:-q], axis=1)))

    # ---- the straight filament at the late orientation -----------------------
    late = states[-1]
    accurate = with_tangent_method(
        scene.replace({"integrator.rtol": p["orbit_rtol"], "integrator.atol": p["orbit_rtol"]})
    )
    fmap_acc = ShapeMap(accurate, jvp_method="tangent")
    z_straight = straightened(fmap_acc, late)
    for _ in range(int(p["straight_periods"])):
        z_straight = straightened(fmap_acc, fmap_acc.step(z_straight))
    angle = shape_measures(fmap_acc, z_straight[None])["orientation"][0]
    say(f"straight state at orientation {angle:.3f} deg")

    def straight_floquet():
        vals, _, count = leading_floquet(fmap_acc, z_straight, int(p["n_eig"]),
                                         float(p["eig_tol"]))  # fmt: skip
        return {"values": vals, "products": count}

    eig_s = _stage(work, "straight_floquet", straight_floquet, timings)
    vals_s, n_s = eig_s["values"], int(eig_s["products"])
    say(f"  multipliers {np.round(vals_s, 6)} ({n_s} products, "
        f"{timings['straight_floquet_s']:.0f} s)")  # fmt: skip

    # ---- the period-1 orbit of the earlier account ---------------------------
    orbit_scene = accurate.replace({"filament.mubar": float(p["orbit_mubar"])})
    fmap_orbit = ShapeMap(orbit_scene, jvp_method="tangent")
    seeds = recurrence_seeds(states[kept], 1, np.inf, fmap_run.difference, None, 0.0)
    seed = min(seeds, key=lambda s: s.distance)
    say(f"period-1 seed at period end {seed.index + kept[0]} (distance {seed.distance:.3g}); "
        f"solving at mubar {float(p['orbit_mubar']):.6g}")  # fmt: skip

    def solve():
        res = periodic_orbit(
            fmap_orbit, states[kept][seed.index], 1, tol=float(p["orbit_tol"]),
            max_iter=int(p["orbit_max_iter"]), floquet=0,
        )  # fmt: skip
        return {"z": res.z_star, "residual": res.residual_norm, "success": int(res.success),
                "n_iter": res.n_iter, "message": res.message}  # fmt: skip

    orbit = _stage(work, "orbit", solve, timings)
    say(f"  {orbit['message']}: residual {float(orbit['residual']):.3g} in "
        f"{int(orbit['n_iter'])} iterations ({timings['orbit_s']:.0f} s)")  # fmt: skip
    z_orbit = np.asarray(orbit["z"])

    def orbit_floquet():
        vals, vecs, count = leading_floquet(fmap_orbit, z_orbit, int(p["n_eig"]),
                                            float(p["eig_tol"]))  # fmt: skip
        return {"values": vals, "vectors": vecs, "products": count}

    eig_o = _stage(work, "orbit_floquet", orbit_floquet, timings)
    vals_o, vecs_o, n_o = eig_o["values"], eig_o["vectors"], int(eig_o["products"])
    say(f"  multipliers {np.round(vals_o, 6)} ({n_o} products, {timings['orbit_floquet_s']:.0f} s)")

    # ---- a period-1 orbit at the run's own mubar, from the same seed -----------
    fmap_here = ShapeMap(accurate, jvp_method="tangent")

    def solve_here():
        res = periodic_orbit(
            fmap_here, states[kept][seed.index], 1, tol=float(p["orbit_tol"]),
            max_iter=int(p["orbit_max_iter"]), floquet=0,
        )  # fmt: skip
        return {"z": res.z_star, "residual": res.residual_norm, "success": int(res.success),
                "n_iter": res.n_iter, "message": res.message}  # fmt: skip

    here = _stage(work, "orbit_here", solve_here, timings)
    z_here = np.asarray(here["z"])
    say(f"at mubar {mubar:.6g}: {here['message']} ({timings['orbit_here_s']:.0f} s)")

    def here_floquet():
        vals, _, count = leading_floquet(fmap_here, z_here, int(p["n_eig"]), float(p["eig_tol"]))
        return {"values": vals, "products": count}

    eig_h = _stage(work, "orbit_here_floquet", here_floquet, timings)
    vals_h = np.asarray(eig_h["values"])
    say(f"  multipliers {np.round(vals_h, 6)} ({timings['orbit_here_floquet_s']:.0f} s)")
    d_here = distances(fmap_run, states, z_here)
    here_shape = shape_measures(fmap_here, z_here[None])
    d_orbits = distances(fmap_run, z_here[None], z_orbit)

    basis, labels = real_basis(vals_o, vecs_o)
    coords, left_out = floquet_coordinates(fmap_run, states, z_orbit, basis)
    d_orbit = distances(fmap_run, states, z_orbit)
    flat = np.array([straightened(fmap_run, z) for z in states])
    d_straight = np.linalg.norm(fmap_run.difference(states, flat), axis=1) / np.linalg.norm(
        states, axis=1
    )

    # ---- Lyapunov exponents of the trajectory ---------------------------------
    lyap = []
    for start, periods, eps in p["lyapunov_runs"]:
        start, periods, eps = int(start), int(periods), float(eps)

        def estimate(start=start, periods=periods, eps=eps):
            res = filament_lyapunov(
                scene, positions[start], n_steps=periods, eps=eps, n_blocks=5
            )  # fmt: skip
            return {"exponent": res.exponent, "stderr": res.stderr, "running": res.running}

        name = f"lyapunov_{start}_{periods}_{eps:g}"
        got = _stage(work, name, estimate, timings)
        wall = timings[f"{name}_s"]
        lyap.append((start, periods, eps, float(got["exponent"]), float(got["stderr"]), wall))
        say(f"Lyapunov from period end {start}, {periods} periods, eps {eps:g}: "
            f"{lyap[-1][3]:.4g} +- {lyap[-1][4]:.2g} per period ({wall:.0f} s)")  # fmt: skip

    first, periods, tan_rtol = p["tangent_lyapunov"]
    first, periods = int(first), int(periods)
    fmap_tan = fmap_acc.with_rtol(float(tan_rtol))
    tan = _stage(
        work,
        f"tangent_lyapunov_{first}_{periods}_{float(tan_rtol):g}",
        lambda: {"logs": tangent_lyapunov(fmap_tan, states[first : first + periods])},
        timings,
    )
    tan_logs = np.asarray(tan["logs"])
    say(f"tangent growth from period end {first}: mean {tan_logs.mean():.4g}, second half "
        f"{tan_logs[periods // 2 :].mean():.4g} per period")  # fmt: skip

    # ---- the shape inside a period -------------------------------------------
    samples = int(p["within_period_samples"])
    starts_in = [int(k) for k in p["within_period_starts"]]

    def within():
        from ..simulate import simulate

        rows = []
        record = {"record.periods": 1, "record.samples_per_period": samples}
        for k in starts_in:
            res = simulate(scene.replace(record), positions[k])
            rows.append(res.sample_positions)
        res = simulate(orbit_scene.replace(record), fmap_orbit.to_positions(z_orbit))
        rows.append(res.sample_positions)
        times = res.sample_times / float(scene.derived().period)
        length = scene.filament.length
        rest = scene.derived().rest_length
        from .. import shape

        kl = np.array([np.max(np.abs(shape.curvature(r, rest)), axis=-1) * length for r in rows])
        return {"kappa_L_max": kl, "phase": times}

    inside = _stage(work, f"within_period_{samples}", within, timings)
    say("largest |kappa| L inside a period: "
        + ", ".join(f"{row.max():.3g}" for row in inside["kappa_L_max"]))  # fmt: skip

    n = np.arange(n_total)
    data = {
        "within_kappa_L_max": (("within_case", "within_sample"), inside["kappa_L_max"]),
        "within_phase": (("within_sample",), inside["phase"]),
        "tangent_log_growth": (("tangent_period",), tan_logs),
        "kappa_L_max": (("period_end",), measures["kappa_L_max"]),
        "orientation": (("period_end",), measures["orientation"]),
        "theta": (("period_end",), measures["theta"]),
        "distance_straight_state": (("period_end",), d_straight),
        "distance_orbit_state": (("period_end",), d_orbit["state"]),
        "distance_orbit_curvature": (("period_end",), d_orbit["curvature"]),
        "distance_orbit_orientation": (("period_end",), d_orbit["orientation"]),
        "floquet_coordinate": (("period_end", "direction"), coords),
        "floquet_left_out": (("period_end",), left_out),
        "closest_return_curvature": (("return_period",), returns_kappa),
        "closest_return_state": (("return_period",), returns_state),
        "straight_floquet_real": (("multiplier",), vals_s.real),
        "straight_floquet_imag": (("multiplier",), vals_s.imag),
        "orbit_floquet_real": (("multiplier",), vals_o.real),
        "orbit_floquet_imag": (("multiplier",), vals_o.imag),
        "orbit_state": (("component",), z_orbit),
        "here_state": (("component",), z_here),
        "here_floquet_real": (("multiplier",), vals_h.real),
        "here_floquet_imag": (("multiplier",), vals_h.imag),
        "distance_here_state": (("period_end",), d_here["state"]),
        "distance_here_curvature": (("period_end",), d_here["curvature"]),
        "straight_state": (("component",), z_straight),
        "lyapunov_start": (("lyapunov",), np.array([v[0] for v in lyap], np.int32)),
        "lyapunov_periods": (("lyapunov",), np.array([v[1] for v in lyap], np.int32)),
        "lyapunov_eps": (("lyapunov",), np.array([v[2] for v in lyap])),
        "lyapunov_exponent": (("lyapunov",), np.array([v[3] for v in lyap])),
        "lyapunov_stderr": (("lyapunov",), np.array([v[4] for v in lyap])),
        "lyapunov_wall_time_s": (("lyapunov",), np.array([v[5] for v in lyap])),
    }
    ds = xr.Dataset(
        data,
        coords={
            "period_end": n,
            "return_period": np.arange(1, p_max + 1),
            "direction": np.array(labels, dtype=str),
            "multiplier": np.arange(vals_s.size),
            "component": np.arange(z_orbit.size),
            "lyapunov": np.arange(len(lyap)),
            "tangent_period": np.arange(first, first + periods),
            "within_case": np.array([f"period end {k}" for k in starts_in] + ["orbit"]),
        },
    )
    attrs = scene_attrs(scene)
    attrs.update({f"fig3.param.{k}": attr_value(v) for k, v in p.items()})
    attrs.update({f"fig3.{k}": v for k, v in timings.items()})
    attrs.update(
        {
            "fig3.run_files": ",".join(str(x) for x in run_paths),
            "fig3.mubar": mubar,
            "fig3.orbit_seed_period_end": int(seed.index + kept[0]),
            "fig3.orbit_seed_distance": float(seed.distance),
            "fig3.orbit_residual": float(orbit["residual"]),
            "fig3.orbit_success": int(orbit["success"]),
            "fig3.orbit_iterations": int(orbit["n_iter"]),
            "fig3.orbit_message": str(orbit["message"]),
            "fig3.orbit_kappa_L_max": float(
                shape_measures(fmap_orbit, z_orbit[None])["kappa_L_max"][0]
            ),
            "fig3.orbit_orientation": float(
                shape_measures(fmap_orbit, z_orbit[None])["orientation"][0]
            ),
            "fig3.orbit_floquet_products": n_o,
            "fig3.here_residual": float(here["residual"]),
            "fig3.here_success": int(here["success"]),
            "fig3.here_iterations": int(here["n_iter"]),
            "fig3.here_message": str(here["message"]),
            "fig3.here_kappa_L_max": float(here_shape["kappa_L_max"][0]),
            "fig3.here_orientation": float(here_shape["orientation"][0]),
            "fig3.here_to_orbit_state": float(d_orbits["state"][0]),
            "fig3.here_to_orbit_curvature": float(d_orbits["curvature"][0]),
            "fig3.straight_floquet_products": n_s,
            "fig3.integrator": f"{scene.integrator.method} rtol {scene.integrator.rtol:g}",
        }
    )
    out = file_attrs(
        "filsim: what the trajectory at one grid point lives on",
        "A stroboscopic trajectory of the filament measured against a period-1 orbit and the "
        "straight filament: shapes, distances in three norms, closest returns, Floquet "
        "multipliers and directions, Lyapunov estimates and the shape inside a period.",
    )
    out.update(attrs)
    ds.attrs.update(netcdf_attrs(out))
    long_names = {
        "kappa_L_max": "largest |curvature| times the filament length at the period end",
        "orientation": "end-to-end orientation at the period end [deg]",
        "theta": "Theta at the period end",
        "distance_straight_state": "relative distance to the straightened state, all unknowns",
        "distance_orbit_state": "relative distance to the period-1 orbit, all unknowns",
        "distance_orbit_curvature": "relative distance to the period-1 orbit, curvature",
        "distance_orbit_orientation": "end-to-end orientation minus the orbit's [deg]",
        "distance_here_state": "relative distance to the last iterate at the run's mubar",
        "distance_here_curvature": "relative curvature distance to that last iterate",
        "floquet_coordinate": "coordinate of z_n - z* along the orbit's Floquet directions",
        "floquet_left_out": "fraction of |z_n - z*| outside those directions",
        "closest_return_curvature": "closest return after p periods, curvature norm",
        "closest_return_state": "closest return after p periods, all unknowns",
        "straight_floquet_real": "multiplier of the straightened state, real part",
        "straight_floquet_imag": "multiplier of the straightened state, imaginary part",
        "orbit_floquet_real": "multiplier of the period-1 orbit, real part",
        "orbit_floquet_imag": "multiplier of the period-1 orbit, imaginary part",
        "here_floquet_real": "multiplier at the last iterate at the run's mubar, real part",
        "here_floquet_imag": "multiplier at the last iterate at the run's mubar, imaginary part",
        "orbit_state": "the period-1 orbit's point z*",
        "here_state": "the last Newton iterate at the run's mubar",
        "straight_state": "the straightened late state",
        "tangent_log_growth": "ln |DP(z_n) v_n| along the stored trajectory",
        "within_kappa_L_max": "largest |curvature| times the length inside one period",
        "within_phase": "time within the period over T",
        "lyapunov_start": "first period end of the estimate",
        "lyapunov_periods": "periods of the estimate",
        "lyapunov_eps": "perturbation over all beads (model length)",
        "lyapunov_exponent": "two-trajectory Lyapunov estimate per period",
        "lyapunov_stderr": "its block standard error",
        "lyapunov_wall_time_s": "wall time of the estimate",
        "period_end": "period end n",
        "return_period": "return period p",
        "direction": "Floquet direction of the orbit",
        "multiplier": "multiplier rank",
        "component": "component of z",
        "lyapunov": "estimate index",
        "tangent_period": "period end of the tangent growth",
        "within_case": "start of the period sampled",
        "within_sample": "sample within the period",
    }
    for name in ("theta",):
        ds[name].attrs["units"] = "rad"
    ds["lyapunov_wall_time_s"].attrs["units"] = "s"
    complete_cf(ds, long_names)
    write_dataset(ds, output)
    return ds


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(
        prog="python -m filsim.studies.fig3",
        description=(
            "Measure what the trajectory at one grid point lives on into a NetCDF "
            "(docs/orbits-fig3.md; its page: python -m filsim.report.fig3)."
        ),
    )
    parser.add_argument("runs", nargs="+", help="a run and the runs continuing it, in order")
    parser.add_argument("-o", "--output", required=True, help="the study's NetCDF")
    parser.add_argument("--work", help="folder where the long stages keep their results")
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a setting of filsim.studies.fig3.FIG3_DEFAULTS (YAML value)",
    )
    args = parser.parse_args(argv)
    import yaml

    params = {}
    for item in args.set:
        key, _, value = item.partition("=")
        if key not in FIG3_DEFAULTS:
            parser.error(f"--set {key}: not one of {sorted(FIG3_DEFAULTS)}")
        params[key] = yaml.safe_load(value)
    fig3_study_to_file(args.runs, params, args.output, work=args.work)


if __name__ == "__main__":
    main()
