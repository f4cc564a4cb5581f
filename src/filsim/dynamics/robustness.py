"""Robustness of the phase labels: every grid point's labels across its runs.

Each point of the phase grid is labelled once per run (:mod:`.phase_grid`:
the base run, the long run, and variants with another resolution, tolerance
or initial perturbation). A label here is the phase with its period where
the period names it (``periodic-3``); straight, buckled, complex and
complex_transient carry none. The labels of one point agree when all runs
give the same one; the consensus is the most frequent label (ties go to the
base run's label, then to the first run in the order given), and a run
*changed the label* when its label differs from the base run's.

:func:`robustness_to_files` writes the dataset of fig. 2A: the consensus
phase of every (sigma, mubar) point (``phase_code``, ``period``, ``valid``:
the variables a phase diagram is read from) with every run's label and
evidence along ``variant``; and the tables: every point with its labels and
whether they agree (the points where they disagree with what changed the
label), and the lowest mubar of buckling per sigma, bracketed by grid points.
"""

from __future__ import annotations

import csv
import math
from collections import Counter
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import xarray as xr

from ..io import complete_cf, file_attrs, grid_point, quantity, read_dataset, write_dataset
from .phase_grid import BASE
from .phases import PHASES


def label_of(phase: str, period: int) -> str:
    """The label that robustness compares: the phase, with the period if periodic."""
    if phase not in PHASES:
        raise ValueError(f"phase {phase!r}: not one of {PHASES}")
    return f"periodic-{int(period)}" if phase == "periodic" else phase


def consensus(labels: Sequence[str], base_index: int = 0) -> tuple[str, int]:
    """``(consensus label, runs giving it)``: the most frequent of ``labels``.

    A tie goes to ``labels[base_index]`` if it is among the most frequent,
    else to the first of them in ``labels``' order. Empty labels (a missing
    run) do not vote.
    """
    votes = Counter(label for label in labels if label)
    if not votes:
        return "", 0
    top = max(votes.values())
    tied = [label for label in labels if label and votes[label] == top]
    base = labels[base_index] if 0 <= base_index < len(labels) else ""
    return (base if base in tied else tied[0]), top


# per-run variables gathered from the points' label files:
# name there -> (name here, dtype, fill)
_PER_RUN = {
    "phase_code": ("run_phase_code", np.int8, -1),
    "period": ("run_period", np.int32, -1),
    "residual": ("run_residual", np.float64, np.nan),
    "settle_index": ("run_settle_index", np.int32, -2),
    "max_curvature_L": ("run_max_curvature_L", np.float64, np.nan),
    "theta_period": ("run_theta_period", np.int32, -1),
    "valid": ("run_valid", np.int8, -1),
    "lyapunov_exponent": ("run_lyapunov_exponent", np.float64, np.nan),
    "run_wall_time_s": ("run_wall_time", np.float64, np.nan),
    "run_periods": ("periods_judged", np.int32, -1),
    "run_periods_completed": ("run_periods", np.int32, -1),
    "run_n_beads": ("n_beads", np.int32, -1),
    "run_rtol": ("rtol", np.float64, np.nan),
    "run_noise": ("noise", np.float64, np.nan),
    "run_seed": ("seed", np.int32, -1),
}
_LONG_NAMES = {
    "run_phase_code": "dynamical phase of the run (code)",
    "run_period": "period of the run's shape in periods T, 0 if none",
    "run_residual": "relative residual of the run's period",
    "run_settle_index": "strobe index from which the run's period holds, -1 if never",
    "run_max_curvature_L": "max |kappa| L after the transient",
    "run_theta_period": "period of the run's Theta_n, 0 if none",
    "run_valid": "1 unless the run's filament crossed itself",
    "run_lyapunov_exponent": "largest Lyapunov exponent of the period map, per T",
    "run_wall_time": "wall time of the run",
    "periods_judged": "periods classified",
    "run_periods": "periods the run went",
    "n_beads": "beads N",
    "rtol": "integrator rtol (= atol)",
    "noise": "initial noise, relative to L",
    "seed": "seed of the initial noise",
}


def robustness_dataset(points: Sequence[xr.Dataset], variants: Sequence[str]) -> xr.Dataset:
    """Gather the points' label files into fig. 2A's dataset: the consensus and every run.

    ``points``: one dataset per grid point, its labels along ``variant``
    (:func:`filsim.dynamics.phase_files.classify_point_to_file`).
    ``variants``: the runs' names in the order they vote (the base run first).

    Variables (sigma, mubar), NaN where no run was labelled: ``phase_code``
    and ``period`` of the consensus, ``valid`` (1 unless a run crossed
    itself), the base run's ``residual``, ``max_curvature_L`` and
    ``lyapunov_exponent``; ``consensus`` (text), ``n_agreeing``, ``n_runs``,
    ``agree`` (1 when every run gives the same label) and ``changed_by``
    (the runs whose label differs from the base run's, comma-separated).
    Variables (variant, sigma, mubar): each run's classification
    (``run_phase_code``, ``run_period``, ...), ``label`` (text), ``changed``
    (1 where it differs from the base run's), and the run's cost, beads,
    tolerance, initial noise and seed.
    """
    variants = list(variants)
    if BASE not in variants:
        raise ValueError(f"the variants {variants} lack the base run {BASE!r}")
    coords = [grid_point(p) for p in points]
    sigmas = sorted({s for _, s in coords})
    mubars = sorted({m for m, _ in coords})
    shape = (len(variants), len(sigmas), len(mubars))
    data = {here: np.full(shape, fill, dtype=dt) for here, dt, fill in _PER_RUN.values()}
    labels = np.full(shape, "", dtype=object)
    seen = set()
    for point, (mubar, sigma) in zip(points, coords, strict=True):
        i, j = sigmas.index(sigma), mubars.index(mubar)
        if (i, j) in seen:
            raise ValueError(f"two label files for sigma {sigma}, mubar {mubar}")
        seen.add((i, j))
        for variant in point["variant"].values:
            variant = str(variant)
            if variant not in variants:
                raise ValueError(f"label of variant {variant!r}: not one of {variants}")
            run = point.sel(variant=variant)
            key = (variants.index(variant), i, j)
            for there, (here, *_rest) in _PER_RUN.items():
                if there in run:
                    data[here][key] = run[there].values
            labels[key] = label_of(str(run["phase"].values), int(run["period"].values))
    base = variants.index(BASE)
    cons = np.full(shape[1:], "", dtype=object)
    n_agree = np.zeros(shape[1:], dtype=np.int32)
    n_runs = np.zeros(shape[1:], dtype=np.int32)
    changed = np.zeros(shape, dtype=np.int8)
    changed_by = np.full(shape[1:], "", dtype=object)
    for i, j in np.ndindex(*shape[1:]):
        column = [str(v) for v in labels[:, i, j]]
        cons[i, j], n_agree[i, j] = consensus(column, base)
        n_runs[i, j] = sum(1 for v in column if v)
        for k, label in enumerate(column):
            changed[k, i, j] = int(bool(label) and bool(column[base]) and label != column[base])
        changed_by[i, j] = ",".join(v for k, v in enumerate(variants) if changed[k, i, j])
    labelled = n_runs > 0
    cons_code = np.array(
        [PHASES.index(_phase_of(c)) if c else np.nan for c in cons.ravel()], dtype=np.float64
    ).reshape(shape[1:])
    cons_period = np.array(
        [_period_of(c) if c else np.nan for c in cons.ravel()], dtype=np.float64
    ).reshape(shape[1:])
    crossed = (data["run_valid"] == 0).any(axis=0)
    valid = np.where(labelled, (~crossed).astype(float), np.nan)
    agree = (n_agree == n_runs) & (n_runs == len(variants))
    dims3, dims2 = ("variant", "sigma", "mubar"), ("sigma", "mubar")
    ds = xr.Dataset(coords={"variant": variants, "sigma": sigmas, "mubar": mubars})
    # the grid (sigma, mubar): what a phase diagram is read from
    flags = np.arange(len(PHASES), dtype=np.float64)
    ds["phase_code"] = (
        dims2,
        cons_code,
        quantity("dynamical phase of the consensus (code; NaN: not run)", "1")
        | {"flag_values": flags, "flag_meanings": " ".join(PHASES)},
    )
    ds["period"] = (dims2, cons_period, quantity("period of the consensus, 0 if none", "1"))
    ds["valid"] = (dims2, valid, quantity("1 unless a run of the point crossed itself", "1"))
    for there, name in (
        ("run_residual", "residual"),
        ("run_max_curvature_L", "max_curvature_L"),
        ("run_lyapunov_exponent", "lyapunov_exponent"),
    ):
        ds[name] = (dims2, data[there][base], quantity(f"base run: {_LONG_NAMES[there]}", "1"))
    ds["consensus"] = (dims2, cons.astype(str), quantity("most frequent label", "1"))
    ds["n_agreeing"] = (dims2, n_agree, quantity("runs giving the consensus", "1"))
    ds["n_runs"] = (dims2, n_runs, quantity("runs labelled", "1"))
    ds["agree"] = (dims2, agree.astype(np.int8), quantity("1 if every run gives one label", "1"))
    ds["changed_by"] = (
        dims2,
        changed_by.astype(str),
        quantity("runs whose label differs from the base run's", "1"),
    )
    # every run (variant, sigma, mubar)
    for here, values in data.items():
        units = "s" if here == "run_wall_time" else "1"
        ds[here] = (dims3, values, quantity(_LONG_NAMES[here], units))
    ds["run_phase_code"].attrs.update(
        flag_values=np.arange(len(PHASES), dtype=np.int8), flag_meanings=" ".join(PHASES)
    )
    ds["label"] = (dims3, labels.astype(str), quantity("phase label of the run (periodic-n)", "1"))
    ds["changed"] = (
        dims3,
        changed,
        quantity("1 if the run's label differs from the base run's", "1"),
    )
    complete_cf(
        ds,
        {
            "variant": "the run: base, long, or the variant changed",
            "sigma": "frequency ratio sigma = omega / S",
            "mubar": "mubar",
        },
    )
    ds.attrs.update(
        file_attrs(
            "filsim phase diagram with robustness runs",
            "The dynamical phase of every (sigma, mubar) point of the phase grid (paper fig. "
            "2A) as the consensus of its runs (base, long, and variants in resolution, "
            "tolerance and initial noise), with every run's label and evidence.",
        )
    )
    first = points[0]
    base_part = first.sel(variant=BASE) if BASE in first["variant"].values else first
    ds.attrs.update({k: v for k, v in base_part.attrs.items() if k.startswith("phases.")})
    ds.attrs["variants"] = ",".join(variants)
    ds.attrs["robust_fraction"] = float(agree[labelled].mean()) if labelled.any() else math.nan
    return ds


def _phase_of(label: str) -> str:
    return "periodic" if label.startswith("periodic-") else label


def _period_of(label: str) -> int:
    if label.startswith("periodic-"):
        return int(label.split("-", 1)[1])
    return {"straight": 1, "buckled": 1, "complex": 0}.get(label, -1)


def variant_changes(ds: xr.Dataset) -> dict[str, str]:
    """What each run changes against the base run, in words (from the runs' settings)."""
    base = ds.sel(variant=BASE)
    out = {}
    for variant in ds["variant"].values:
        sel = ds.sel(variant=variant)
        parts = []
        for var, text in (
            ("n_beads", "N = {:.0f}"),
            ("rtol", "rtol {:g}"),
            ("noise", "noise {:g} L"),
            ("seed", "seed {:.0f}"),
            ("periods_judged", "{:.0f} periods"),
        ):
            mine, theirs = _typical(sel[var].values), _typical(base[var].values)
            if np.isfinite(mine) and np.isfinite(theirs) and mine != theirs:
                parts.append(text.format(mine))
        out[str(variant)] = ", ".join(parts) if parts else "nothing"
    return out


def _typical(values: np.ndarray) -> float:
    v = np.asarray(values, dtype=float).ravel()
    v = v[np.isfinite(v) & (v >= 0)]
    return float(np.median(v)) if v.size else math.nan


def buckling_threshold(ds: xr.Dataset, labels: str = "consensus") -> list[dict]:
    """Per sigma, the lowest mubar of buckling bracketed by grid points.

    ``labels``: the (sigma, mubar) text variable to read (the consensus, or
    ``label`` of one variant after ``.sel(variant=...)``). ``straight_below``
    is the largest straight mubar below ``buckled_from``, the lowest mubar
    that is not straight; either is nan where the grid holds none.
    """
    rows = []
    mubars = ds["mubar"].values
    for sigma in ds["sigma"].values:
        column = [str(v) for v in ds[labels].sel(sigma=sigma).values]
        bent = [k for k, v in enumerate(column) if v and v != "straight"]
        straight = [k for k, v in enumerate(column) if v == "straight"]
        first = bent[0] if bent else None
        below = [k for k in straight if first is None or k < first]
        above_straight = [k for k in straight if first is not None and k > first]
        rows.append(
            {
                "sigma": float(sigma),
                "straight_below": float(mubars[below[-1]]) if below else math.nan,
                "buckled_from": float(mubars[first]) if first is not None else math.nan,
                "straight_points": len(straight),
                "straight_above_threshold": len(above_straight),
            }
        )
    return rows


# --------------------------------------------------------------------------
# tables
# --------------------------------------------------------------------------


def _fmt(value) -> str:
    if isinstance(value, float):
        return "" if math.isnan(value) else f"{value:.4g}"
    return str(value)


def markdown_table(header: Sequence[str], rows: Sequence[Sequence]) -> str:
    """A GitHub-flavoured Markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(_fmt(v) for v in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def write_csv(path: str | Path, header: Sequence[str], rows: Sequence[Sequence]) -> None:
    """Write a CSV atomically (through a temporary file beside it)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(header)
        writer.writerows([[_fmt(v) for v in row] for row in rows])
    tmp.replace(path)


def write_text(path: str | Path, text: str) -> None:
    """Write a text file atomically."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text)
    tmp.replace(path)


def _provenance_line(ds: xr.Dataset) -> str:
    return (
        f"filsim {ds.attrs.get('filsim_version', '?')}, git {ds.attrs.get('git_revision', '?')}, "
        f"written {ds.attrs.get('created_utc', '?')}"
    )


def label_rows(ds: xr.Dataset) -> tuple[list[str], list[list]]:
    """Every point: mubar, sigma, consensus, agree, runs agreeing, each run's label, changed_by."""
    variants = [str(v) for v in ds["variant"].values]
    header = ["mubar", "sigma", "consensus", "agree", "agreeing", *variants, "changed_by"]
    rows = []
    for sigma in ds["sigma"].values:
        for mubar in ds["mubar"].values:
            at = ds.sel(sigma=sigma, mubar=mubar)
            if int(at["n_runs"]) == 0:
                continue
            rows.append(
                [
                    float(mubar),
                    float(sigma),
                    str(at["consensus"].values),
                    "yes" if int(at["agree"]) else "no",
                    f"{int(at['n_agreeing'])}/{len(variants)}",
                    *[str(v) for v in at["label"].values],
                    str(at["changed_by"].values),
                ]
            )
    return header, rows


def robustness_to_files(
    paths: Sequence[str | Path],
    variants: Sequence[str],
    *,
    output: str | Path,
    robustness_csv: str | Path,
    robustness_md: str | Path,
    buckling_csv: str | Path,
    buckling_md: str | Path,
) -> xr.Dataset:
    """Gather the label files into ``output`` (:func:`robustness_dataset`) and write the tables.

    ``robustness_csv``: one row per point (:func:`label_rows`: the consensus,
    whether the runs agree, every run's label, the runs that changed it).
    ``robustness_md``: the fraction of robust points, what each run changes
    and how many labels it changed, the points whose runs disagree, then
    every point. ``buckling_*``: :func:`buckling_threshold` per sigma.
    """
    ds = robustness_dataset([read_dataset(p) for p in paths], variants)
    write_dataset(ds, output)
    header, rows = label_rows(ds)
    write_csv(robustness_csv, header, rows)
    bad = [row for row in rows if row[3] == "no"]
    changes = variant_changes(ds)
    per_variant = [
        [
            v,
            changes[v],
            int(ds["changed"].sel(variant=v).sum()),
            float(np.nansum(ds["run_wall_time"].sel(variant=v).values)),
            _per_period(ds, v),
        ]
        for v in variants
    ]
    text = "# Phase labels that depend on what should not matter\n\n"
    text += f"{_summary(ds)}\n\n"
    text += markdown_table(
        ["run", "changes", "labels changed", "run wall time [s]", "wall time per period [s]"],
        per_variant,
    )
    text += "\nThe points whose runs disagree (`changed_by`: the runs whose label differs "
    text += "from the base run's):\n\n"
    text += markdown_table(header, bad) if bad else "none\n"
    text += "\nEvery point:\n\n" + markdown_table(header, rows)
    write_text(robustness_md, f"{text}\n{_provenance_line(ds)}\n")
    threshold = buckling_threshold(ds)
    b_header = ["sigma", "straight_below", "buckled_from", "straight_points", "straight_above"]
    b_rows = [
        [
            r["sigma"],
            r["straight_below"],
            r["buckled_from"],
            r["straight_points"],
            r["straight_above_threshold"],
        ]
        for r in threshold
    ]
    write_csv(buckling_csv, b_header, b_rows)
    write_text(
        buckling_md,
        "# Lowest mubar of buckling per sigma (consensus labels)\n\n"
        "`straight_below`: the largest straight grid mubar below `buckled_from`, the lowest "
        "grid mubar that is not straight; `straight_above`: straight points above it.\n\n"
        f"{markdown_table(b_header, b_rows)}\n{_provenance_line(ds)}\n",
    )
    return ds


def _per_period(ds: xr.Dataset, variant: str) -> float:
    wall = ds["run_wall_time"].sel(variant=variant).values
    periods = ds["run_periods"].sel(variant=variant).values.astype(float)
    ok = np.isfinite(wall) & (periods > 0)
    return float(wall[ok].sum() / periods[ok].sum()) if ok.any() else math.nan


def _summary(ds: xr.Dataset) -> str:
    agree = ds["agree"].values
    n = int((ds["n_runs"].values > 0).sum())
    k = int(agree.sum())
    runs = ", ".join(str(v) for v in ds["variant"].values)
    return (
        f"{k} of {n} points have one label in all {ds.sizes['variant']} runs ({runs}): "
        f"{100.0 * k / max(n, 1):.1f} % robust."
    )
