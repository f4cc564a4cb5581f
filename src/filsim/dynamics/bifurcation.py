"""The bifurcation diagram of Theta over mubar (the paper's figure 4), from run files.

Each run gives Theta at its period ends after the transient, and its
classification (:func:`filsim.dynamics.phases.classify`), so that the
diagram can say which attractor each mubar settles on. The *attractor
period* of a run is the period it ends on: that of a buckled or periodic
run, the settled period of a complex transient, 0 for complex (chaotic up
to the longest period looked for).

:func:`window_edges` locates a periodic window (the period-3 one of the
paper) along mubar: the contiguous mubar values whose attractor has the
window's period, or a period-doubling of it, and the values just outside
that bracket each edge. :func:`explained_fraction` measures how far
Theta_{n+1} is a function of Theta_n, i.e. how far the one-dimensional
Theta map that the paper's Li-Yorke argument uses exists.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from ..io import complete_cf, file_attrs, grid_point, read_run, write_dataset
from .phase_files import PHASE_DEFAULTS
from .phases import PHASES, classify
from .robustness import markdown_table, write_csv, write_text

# The paper's statement on figure 4 (section III.C): "We find period two, period
# four and period three solutions and also chaotic ones."
PAPER_PERIODS = (2, 4, 3)

# periods: a run whose periodic end has held for fewer than this many of its last
# periods is counted apart. Near the period-3 window such ends are often a laminar
# stretch of intermittent chaos that a longer run leaves again (docs/comparison.md)
SHORT_HOLD = 100


def attractor_period(phase: str, period: int) -> int:
    """The period a run ends on: 1 straight or buckled, p periodic, the settled period of
    a complex transient, 0 complex."""
    if phase == "complex":
        return 0
    if phase in ("straight", "buckled"):
        return 1
    return int(period)


def bifurcation_dataset(
    paths: Sequence[str | Path], transient: int, phases: dict[str, Any] | None = None
) -> xr.Dataset:
    """Theta at every period end after ``transient`` per mubar, with each run's phase.

    ``phases``: the classification settings (the workflow's ``phases``
    section; the Lyapunov estimate is not made). Variables (mubar, sample):
    ``theta``; (mubar): ``phase_code``, ``period``, ``attractor_period``,
    ``theta_period``, ``settle_index``, ``valid``, ``run_wall_time``.
    """
    params = PHASE_DEFAULTS | dict(phases or {})
    rows = []
    sigma = None
    for path in paths:
        run = read_run(path)
        mubar, sigma_here = grid_point(run)
        if sigma is not None and sigma_here != sigma:
            raise ValueError(f"{path}: sigma {sigma_here}, the other runs have {sigma}")
        sigma = sigma_here
        verdict = classify(
            run,
            transient=int(transient),
            tol=float(params["tol"]),
            max_period=int(params["max_period"]),
            straight_tol=float(params["straight_tol"]),
        )
        rows.append((mubar, np.asarray(run["theta"].values)[transient + 1 :], verdict, run))
    rows.sort(key=lambda row: row[0])
    n_samples = max((row[1].size for row in rows), default=0)
    theta = np.full((len(rows), n_samples), np.nan)
    for k, row in enumerate(rows):
        theta[k, : row[1].size] = row[1]

    def per_run(values, dtype, long_name, units="1"):
        return ("mubar", np.asarray(values, dtype=dtype), {"long_name": long_name, "units": units})

    verdicts = [row[2] for row in rows]
    ds = xr.Dataset(
        {
            "theta": (
                ("mubar", "sample"),
                theta,
                {"units": "rad", "long_name": "Theta at period ends after the transient"},
            ),
            "phase_code": per_run(
                [PHASES.index(v.label) for v in verdicts], np.int8, "phase (code)"
            ),
            "period": per_run([v.period for v in verdicts], np.int32, "period of the shape"),
            "attractor_period": per_run(
                [attractor_period(v.label, v.period) for v in verdicts],
                np.int32,
                "period the run ends on, 0 if complex",
            ),
            "theta_period": per_run([v.theta_period for v in verdicts], np.int32, "Theta period"),
            "settle_index": per_run([v.settle_index for v in verdicts], np.int32, "settle index"),
            "valid": per_run([int(v.valid) for v in verdicts], np.int8, "1 unless self-crossing"),
            "run_wall_time": per_run(
                [float(row[3].attrs["wall_time_s"]) for row in rows], np.float64, "run", "s"
            ),
        },
        coords={
            "mubar": np.array([row[0] for row in rows]),
            "sample": np.arange(n_samples) + transient + 1,
        },
    )
    ds["sample"].attrs["long_name"] = "period index n of the sample"
    ds["phase_code"].attrs.update(
        flag_values=np.arange(len(PHASES), dtype=np.int8), flag_meanings=" ".join(PHASES)
    )
    complete_cf(ds, {"mubar": "mubar"})
    ds.attrs.update(
        file_attrs(
            "filsim Theta at period ends against mubar",
            "Theta_n at every period end of each run after the transient, per mubar, at one "
            "sigma, with the phase and the period each run ends on (the bifurcation diagram, "
            "paper fig. 4).",
        )
    )
    ds.attrs.update(
        {
            "transient": int(transient),
            **{f"phases.{k}": v for k, v in params.items() if k in ("tol", "max_period")},
        }
    )
    if sigma is not None:
        ds.attrs["flow.sigma"] = sigma
    if rows:
        first = rows[0][3].attrs
        for key in ("integrator.method", "integrator.rtol", "filament.n_beads"):
            ds.attrs[key] = first[key]
        ds.attrs["run_periods"] = int(rows[0][3].sizes["strobe"] - 1)
    return ds


def bifurcation_to_file(
    paths: Sequence[str | Path],
    transient: int,
    output: str | Path,
    phases: dict[str, Any] | None = None,
    keep: int | None = None,
) -> xr.Dataset:
    """:func:`bifurcation_dataset` written to ``output`` (fig. 4 data); ``keep`` is stored
    as the number of period ends per mubar the figure draws."""
    ds = bifurcation_dataset(paths, transient, phases)
    if keep is not None:
        ds.attrs["keep"] = int(keep)
    write_dataset(ds, output)
    return ds


# --------------------------------------------------------------------------
# windows along mubar
# --------------------------------------------------------------------------


# values of other periods (or chaos) in a row that the window of a period's multiples bridges
FAMILY_GAP = 2


def in_window(period: int, target: int) -> bool:
    """Whether an attractor period belongs to a period-``target`` window (target * 2^k)."""
    if period < target or period % target:
        return False
    ratio = period // target
    return ratio & (ratio - 1) == 0


def runs_of(values: Sequence[bool]) -> list[tuple[int, int]]:
    """``(first, last)`` index of each maximal stretch of True values."""
    out, start = [], None
    for k, v in enumerate(values):
        if v and start is None:
            start = k
        if not v and start is not None:
            out.append((start, k - 1))
            start = None
    if start is not None:
        out.append((start, len(values) - 1))
    return out


def window_edges(
    mubar: Sequence[float],
    periods: Sequence[int],
    target: int = 3,
    near: float | None = None,
    doublings: bool = False,
    multiples: bool = False,
    max_gap: int = 0,
) -> dict[str, Any] | None:
    """The stretch of ``mubar`` whose attractor period is ``target`` (with ``doublings``:
    ``target * 2^k``; with ``multiples``: any multiple of ``target``), nearest to ``near``
    in log mubar, and what lies just outside it.

    ``max_gap``: stretches separated by at most that many values of other periods
    (or chaos) are one stretch; those values are counted in ``gaps``. Why: where
    an orbit's transient is long, a run of fixed length ends on chaos or on an
    unresolved multiple at single values inside a window.
    ``mubar`` sorted ascending; ``periods``: attractor periods (0 chaos).
    Returns ``first``/``last`` (the stretch's ends), ``below``/``above``
    (the neighbouring mubar values outside it, nan at the end of the range),
    their periods ``below_period``/``above_period`` (-1 if none), ``count``
    (values in the stretch, gaps included), ``gaps`` and the periods found
    inside; None if no mubar has the period.
    """
    mubar = np.asarray(mubar, dtype=float)
    periods = np.asarray(periods, dtype=int)
    if np.any(np.diff(mubar) <= 0):
        raise ValueError("mubar must be strictly increasing")
    if multiples:
        member = [int(p) > 0 and int(p) % target == 0 for p in periods]
    elif doublings:
        member = [in_window(int(p), target) for p in periods]
    else:
        member = [int(p) == target for p in periods]
    stretches = runs_of(member)
    if not stretches:
        return None
    merged = [stretches[0]]
    for lo, hi in stretches[1:]:
        if lo - merged[-1][1] - 1 <= max_gap:
            merged[-1] = (merged[-1][0], hi)
        else:
            merged.append((lo, hi))
    stretches = merged
    if near is None:
        first, last = max(stretches, key=lambda s: s[1] - s[0])
    else:

        def distance(stretch):
            lo, hi = np.log(mubar[stretch[0]]), np.log(mubar[stretch[1]])
            x = math.log(near)
            return 0.0 if lo <= x <= hi else min(abs(x - lo), abs(x - hi))

        first, last = min(stretches, key=distance)
    n = mubar.size
    return {
        "target": int(target),
        "doublings": bool(doublings),
        "multiples": bool(multiples),
        "first": float(mubar[first]),
        "last": float(mubar[last]),
        "below": float(mubar[first - 1]) if first > 0 else math.nan,
        "above": float(mubar[last + 1]) if last + 1 < n else math.nan,
        "below_period": int(periods[first - 1]) if first > 0 else -1,
        "above_period": int(periods[last + 1]) if last + 1 < n else -1,
        "count": int(last - first + 1),
        "gaps": int(last - first + 1 - sum(member[first : last + 1])),
        "periods_inside": sorted({int(p) for p in periods[first : last + 1]}),
    }


def label_sequence(periods: Sequence[int]) -> list[tuple[int, int]]:
    """Run-length encoding ``(period, how many in a row)`` of attractor periods along mubar."""
    out: list[tuple[int, int]] = []
    for p in periods:
        if out and out[-1][0] == int(p):
            out[-1] = (int(p), out[-1][1] + 1)
        else:
            out.append((int(p), 1))
    return out


def _period_text(period: int) -> str:
    return {0: "chaos", -1: "(end of range)"}.get(int(period), f"period {int(period)}")


def window_to_files(
    ds: xr.Dataset, target: int, near: float | None, csv_path: str | Path, md_path: str | Path
) -> list[dict[str, Any]]:
    """The window's edges (exact period and with its period doublings) as CSV and Markdown,
    with the attractor periods along the range."""
    mubar = ds["mubar"].values
    periods = ds["attractor_period"].values
    found = [window_edges(mubar, periods, target, near, doublings=d) for d in (False, True)] + [
        window_edges(mubar, periods, target, near, multiples=True, max_gap=FAMILY_GAP)
    ]
    header = [
        "window",
        "below",
        "below_period",
        "first",
        "last",
        "above",
        "above_period",
        "count",
        "gaps",
        "periods_inside",
    ]
    names = (
        f"period {target}",
        f"period {target} x 2^k",
        f"multiples of {target}, gaps <= {FAMILY_GAP}",
    )
    rows = []
    for name, edge in zip(names, found, strict=True):
        if edge is None:
            rows.append([name, *([math.nan] * 6), 0, 0, ""])
            continue
        rows.append(
            [
                name,
                edge["below"],
                _period_text(edge["below_period"]),
                edge["first"],
                edge["last"],
                edge["above"],
                _period_text(edge["above_period"]),
                edge["count"],
                edge["gaps"],
                " ".join(str(p) for p in edge["periods_inside"]),
            ]
        )
    write_csv(csv_path, header, rows)
    sequence = ", ".join(f"{_period_text(p)} x{k}" for p, k in label_sequence(periods))
    lo, hi = float(mubar.min()), float(mubar.max())
    text = (
        f"# The period-{target} window at sigma {ds.attrs.get('flow.sigma', '?')}\n\n"
        f"{mubar.size} log-spaced mubar values from {lo:.4g} to {hi:.4g}, "
        f"{ds.attrs.get('run_periods', '?')} periods each ({ds.attrs.get('integrator.method')}, "
        f"rtol {ds.attrs.get('integrator.rtol')}, N = {ds.attrs.get('filament.n_beads')}); "
        f"attractor period after a transient of {ds.attrs.get('transient')} periods "
        "(0: chaos). The window opens between `below` and `first` and ends between "
        "`last` and `above`. The last row takes any multiple of the period as the window's "
        f"and bridges up to {FAMILY_GAP} values of other periods or chaos in a row (`gaps`: "
        "how many such values lie inside): a run of fixed length ends on chaos or on an "
        "unresolved multiple where an orbit's transient outlasts it.\n\n"
        f"{markdown_table(header, rows)}\n"
        f"Attractor periods in order of increasing mubar: {sequence}.\n\n"
        f"filsim {ds.attrs.get('filsim_version')}, git {ds.attrs.get('git_revision')}\n"
    )
    write_text(md_path, text)
    return [e for e in found if e is not None]


def short_holds(ds: xr.Dataset) -> np.ndarray:
    """True per mubar where the run ends periodic but has held that end for fewer than
    :data:`SHORT_HOLD` periods (its settle index against ``run_periods``)."""
    held = int(ds.attrs["run_periods"]) - ds["settle_index"].values
    return (ds["attractor_period"].values > 0) & (held < SHORT_HOLD)


def periods_summary(ds: xr.Dataset) -> list[list]:
    """Per attractor period found along mubar: how many values, how many of them held it
    for fewer than :data:`SHORT_HOLD` periods at the run's end (:func:`short_holds`),
    lowest and highest mubar, and whether the paper names it for figure 4."""
    mubar = ds["mubar"].values
    periods = ds["attractor_period"].values
    short = short_holds(ds)
    rows = []
    for p in sorted(set(int(v) for v in periods) | set(PAPER_PERIODS) | {0}):
        at = mubar[periods == p]
        named = p == 0 or p in PAPER_PERIODS
        rows.append(
            [
                _period_text(p),
                int(at.size),
                int(short[periods == p].sum()) if p > 0 else "",
                float(at.min()) if at.size else math.nan,
                float(at.max()) if at.size else math.nan,
                "yes" if named else "no",
            ]
        )
    return rows


def summary_to_files(ds: xr.Dataset, csv_path: str | Path, md_path: str | Path) -> None:
    """:func:`periods_summary` as CSV and Markdown (fig. 4 against the paper's statement)."""
    header = [
        "attractor",
        "mubar_values",
        f"held_under_{SHORT_HOLD}_periods",
        "lowest_mubar",
        "highest_mubar",
        "named_by_paper",
    ]
    rows = periods_summary(ds)
    write_csv(csv_path, header, rows)
    write_text(
        md_path,
        f"# Attractors along mubar at sigma {ds.attrs.get('flow.sigma')} (fig. 4)\n\n"
        'The paper: "We find period two, period four and period three solutions and also '
        f'chaotic ones." Here, {ds.sizes["mubar"]} mubar values from '
        f"{float(ds['mubar'].min()):.4g} to {float(ds['mubar'].max()):.4g}, "
        f"{ds.attrs.get('run_periods')} periods each. `held_under_{SHORT_HOLD}_periods`: "
        f"the values whose run had held its periodic end for fewer than {SHORT_HOLD} "
        "periods when it stopped, which may be a laminar stretch of intermittent chaos "
        "rather than the attractor:\n\n"
        f"{markdown_table(header, rows)}\n"
        f"filsim {ds.attrs.get('filsim_version')}, git {ds.attrs.get('git_revision')}\n",
    )


# --------------------------------------------------------------------------
# the Theta return map
# --------------------------------------------------------------------------


def explained_fraction(sequence: Sequence[float], bins: int = 40) -> float:
    """How far ``x_{n+1}`` is a function of ``x_n``: 1 - E[Var(x_{n+1} | x_n)] / Var(x_{n+1}).

    The conditional variance is taken within ``bins`` equal-width bins of
    ``x_n``. A one-dimensional map gives nearly 1 (less the variation of the
    map across one bin); a sequence of independent values gives about
    ``(bins - 1) / n``. nan for fewer than 2 pairs or a constant sequence.
    """
    x = np.asarray(sequence, dtype=float)
    x = x[np.isfinite(x)]
    if x.size < 3:
        return math.nan
    now, nxt = x[:-1], x[1:]
    total = float(np.var(nxt))
    if total == 0.0 or np.ptp(now) == 0.0:
        return math.nan
    edges = np.linspace(now.min(), now.max(), int(bins) + 1)
    which = np.clip(np.searchsorted(edges, now, side="right") - 1, 0, int(bins) - 1)
    within = 0.0
    for b in np.unique(which):
        sel = nxt[which == b]
        within += float(np.sum((sel - sel.mean()) ** 2))
    return 1.0 - within / (total * nxt.size)


def return_map_picks(ds: xr.Dataset, count: int) -> list[int]:
    """Indices of up to ``count`` complex (chaotic) mubar values, spread evenly in log mubar."""
    complex_ = np.flatnonzero(ds["phase_code"].values == PHASES.index("complex"))
    if complex_.size <= count:
        return [int(k) for k in complex_]
    logs = np.log(ds["mubar"].values[complex_])
    targets = np.linspace(logs.min(), logs.max(), count)
    picks = []
    for t in targets:
        order = np.argsort(np.abs(logs - t))
        pick = next(int(complex_[k]) for k in order if int(complex_[k]) not in picks)
        picks.append(pick)
    return sorted(picks)
