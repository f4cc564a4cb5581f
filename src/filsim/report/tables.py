"""Tables of the paper, generated from the configuration and the results.

Table I (parameters) is computed from the base scene and the grid, so it
always says what was run; table II (cycles) comes from the cycle search.
"""

from __future__ import annotations

import csv
import io
import math
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from ..io import grid_point, read_dataset
from ..orbits.stages import PAPER_ACCEPT
from ..scene import Scene


def _atomic_text(path: str | Path, text: str) -> None:
    from ..io import publish_file

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as stream:
            stream.write(text)
        publish_file(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _atomic_csv(path, rows, fields, float_format: str | None = None) -> None:
    """Write ``rows`` (dicts) as CSV with the columns ``fields``, atomically; with
    ``float_format`` (e.g. ``"{:.3g}"``) every float value is formatted by it."""
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=fields)
    writer.writeheader()
    for row in rows:
        if float_format is not None:
            row = {
                k: (float_format.format(v) if isinstance(v, float) else v) for k, v in row.items()
            }
        writer.writerow(row)
    _atomic_text(path, buf.getvalue())


def _fmt_multipliers(mult, n=3) -> str:
    def one(m):
        return f"{m.real:.4g}" if abs(m.imag) <= 1e-12 * max(abs(m), 1e-300) else f"{m:.4g}"

    return " ".join(one(m) for m in mult[:n]) if mult.size else "-"


def _range(lo: float, hi: float, fmt: str = "{:.3g}") -> str:
    return fmt.format(lo) if lo == hi else f"{fmt.format(lo)} - {fmt.format(hi)}"


def parameter_rows(scene_dict: dict[str, Any], mubars, sigmas) -> list[tuple[str, str, str]]:
    """Rows (symbol, value, meaning) of table I for a base scene and a grid."""
    base = Scene.from_dict(scene_dict)
    lo = base.at_point(mubar=max(mubars)).derived()
    hi = base.at_point(mubar=min(mubars)).derived()
    shear = base.flow.shear_rate
    integ = base.integrator
    return [
        ("N", f"{base.filament.n_beads}", "number of beads"),
        ("a", f"{lo.rest_length:.4g}", "rest bond length L/(N-1)"),
        ("d", f"{base.filament.bead_diameter:g}", "bead diameter"),
        ("L", f"{base.filament.length:g}", "filament length"),
        ("B", _range(lo.bending_modulus, hi.bending_modulus), "bending modulus"),
        ("S", f"{shear:g}", "shear-rate amplitude"),
        ("eta", f"{base.fluid.viscosity:g}", "viscosity"),
        ("omega", _range(min(sigmas) * shear, max(sigmas) * shear, "{:g}"), "angular frequency"),
        (
            "Delta",
            f"adaptive ({integ.method}, rtol {integ.rtol:g}, atol {integ.atol:g})",
            "time step",
        ),
        ("mubar", _range(min(mubars), max(mubars)), "8 pi eta S L^4 / B"),
        ("sigma", _range(min(sigmas), max(sigmas), "{:g}"), "omega / S"),
        ("K", f"{base.stretch_ratio:g}", "H a^2 / B"),
    ]


LATEX_SYMBOLS = {
    "eta": r"$\eta$",
    "omega": r"$\omega$",
    "Delta": r"$\Delta$",
    "mubar": r"$\bar\mu$",
    "sigma": r"$\sigma$",
}


def write_table1(scene_dict, mubars, sigmas, csv_path, tex_path) -> None:
    """Write table I as CSV and as a LaTeX tabular."""
    rows = parameter_rows(scene_dict, mubars, sigmas)
    buf = io.StringIO()
    writer = csv.writer(buf)
    writer.writerow(["symbol", "value", "meaning"])
    writer.writerows(rows)
    _atomic_text(csv_path, buf.getvalue())
    lines = [r"\begin{tabular}{ccl}", r"\hline", r"symbol & value & meaning \\", r"\hline"]
    for sym, value, meaning in rows:
        symbol = LATEX_SYMBOLS.get(sym, f"${sym}$")
        lines.append(f"{symbol} & {value.replace('_', ' ')} & {meaning} \\\\")
    lines += [r"\hline", r"\end{tabular}", ""]
    _atomic_text(tex_path, "\n".join(lines))


def write_table2(cycle_files, csv_path, tex_path) -> dict:
    """Table II: periods of the converged orbits per (mubar, sigma), in Sharkovskii order.

    Returns ``{(mubar, sigma): [periods]}`` for the figure of leading periods.
    """
    from ..orbits.sharkovskii import sharkovskii_sorted

    cells: dict[tuple[float, float], list[int]] = {}
    for path in cycle_files:
        ds = read_dataset(path)
        key = grid_point(ds)
        ok = ds["success"].values.astype(bool)
        cells[key] = sharkovskii_sorted(ds["period"].values[ok].tolist())
    mubars = sorted({k[0] for k in cells})
    sigmas = sorted({k[1] for k in cells})
    buf = io.StringIO()
    writer = csv.writer(buf)
    writer.writerow(["mubar"] + [f"sigma={s:g}" for s in sigmas])
    for mu in mubars:
        row = [f"{mu:.3g}"]
        for s in sigmas:
            periods = cells.get((mu, s))
            row.append(",".join(str(p) for p in periods) if periods else "-")
        writer.writerow(row)
    _atomic_text(csv_path, buf.getvalue())
    lines = [r"\begin{tabular}{c" + "c" * len(sigmas) + "}", r"\hline"]
    lines.append(r"$\bar\mu$ \textbackslash\ $\sigma$ & " + " & ".join(f"{s:g}" for s in sigmas))
    lines[-1] += r" \\"
    lines.append(r"\hline")
    for mu in mubars:
        mant, expo = f"{mu:.2e}".split("e")
        entries = []
        for s in sigmas:
            periods = cells.get((mu, s))
            entries.append(",".join(str(p) for p in periods) if periods else "--")
        lines.append(f"${mant}\\times10^{{{int(expo)}}}$ & " + " & ".join(entries) + r" \\")
    lines += [r"\hline", r"\end{tabular}", ""]
    _atomic_text(tex_path, "\n".join(lines))
    return cells


# Table II of the paper: periods of the orbits its solver found (relative
# residual 2e-2, minimal periods not checked); True marks the cells the paper
# stars (chaotic dynamics, only short orbits found so far).
PAPER_TABLE2: dict[tuple[float, float], tuple[tuple[int, ...], bool]] = {
    (3.35e4, 0.75): ((1,), False),
    (3.35e4, 1.0): ((1,), False),
    (3.35e4, 1.25): ((1,), False),
    (4.47e4, 0.75): ((1,), False),
    (4.47e4, 1.0): ((1,), False),
    (4.47e4, 1.25): ((1,), False),
    (6.67e4, 0.75): ((1, 16), False),
    (6.67e4, 1.0): ((1,), False),
    (6.67e4, 1.25): ((1,), False),
    (9.57e4, 0.75): ((1, 4, 20, 22, 23, 27), False),
    (9.57e4, 1.0): ((2, 4, 11), False),
    (9.57e4, 1.25): ((1, 2, 3, 12, 13, 24, 25), False),
    (1.67e5, 0.75): ((1, 2, 10, 14, 33), False),
    (1.67e5, 1.0): ((1, 2, 3), False),
    (1.67e5, 1.25): ((1, 2), False),
    (2.23e5, 0.75): ((1, 2), False),
    (2.23e5, 1.0): ((1, 2, 3), False),
    (2.23e5, 1.25): ((1, 2), False),
    (3.35e5, 0.75): ((1, 2, 3, 4, 5, 7, 9, 10, 15, 19, 22, 23, 31), False),
    (3.35e5, 1.0): ((1, 2), False),
    (3.35e5, 1.25): ((1, 2, 7), False),
    (4.47e5, 0.75): ((1,), False),
    (4.47e5, 1.0): ((1, 2, 3, 5, 6, 7, 13, 19, 37, 41), False),
    (4.47e5, 1.25): ((1,), False),
    (6.70e5, 0.75): ((1, 2, 5, 7, 12, 25, 32, 41, 47, 50, 68, 76, 85, 100, 104), False),
    (6.70e5, 1.0): ((1,), False),
    (6.70e5, 1.25): ((1, 2), False),
    (9.57e5, 0.75): ((1, 126), False),
    (9.57e5, 1.0): ((1, 4, 9), False),
    (9.57e5, 1.25): ((1, 2), False),
    (1.67e6, 0.75): ((1, 50, 54, 62, 65, 66, 70, 80, 86, 108, 132), False),
    (1.67e6, 1.0): ((1, 2, 3, 4, 5, 7, 9, 22, 44), False),
    (1.67e6, 1.25): ((1,), False),
    (2.23e6, 0.75): ((1, 11, 12, 28), False),
    (2.23e6, 1.0): ((1, 2, 45), False),
    (2.23e6, 1.25): ((1,), False),
    (3.34e6, 0.75): ((1, 2, 4, 32), False),
    (3.34e6, 1.0): ((1, 4), False),
    (3.34e6, 1.25): ((1,), False),
    (6.67e6, 0.75): ((1,), True),
    (6.67e6, 1.0): ((1, 17), False),
    (6.67e6, 1.25): ((1,), False),
    (1.67e7, 0.75): ((1,), True),
    (1.67e7, 1.0): ((1,), True),
    (1.67e7, 1.25): ((1,), True),
    (3.35e7, 0.75): ((1,), True),
    (3.35e7, 1.0): ((1,), True),
    (3.35e7, 1.25): ((1,), True),
}


def _paper_cell(mubar: float, sigma: float):
    for (mu, sg), value in PAPER_TABLE2.items():
        if abs(mu - mubar) <= 5e-3 * mu and abs(sg - sigma) <= 1e-9:
            return value
    return None


def _join(periods) -> str:
    return " ".join(str(p) for p in periods) if len(periods) else "-"


def table2_comparison(cycle_files, p_max: int) -> list[dict]:
    """Our table II against the paper's, one row per (mubar, sigma).

    Columns: the paper's periods; ours (converged, minimal, distinct); ours
    that are stable (all multipliers computed inside the unit circle); the
    paper's periods we confirm; the paper's periods up to ``p_max`` (the
    longest we searched: the file's own ``cycles.param.p_max`` where it
    records one) that we did not find; the paper's longer ones (not
    searched); periods we found that the paper does not list; the seeds
    tried and how many converged; ``near_paper_tol``: the solved periods of
    attempts that did not reach our tolerance but ended below the paper's
    acceptance, a relative residual of ``PAPER_ACCEPT`` = 2e-2 (such an
    attempt would have counted as an orbit there; the value is that of the
    authors' public code, FlexibleFilament, not of the paper's text), and the smallest
    residual of a failed attempt; ``closest_return``: for each searched
    period, the trajectory's own smallest relative return in the paper's
    norm (:func:`filsim.cycles.closest_returns`), where the file records it.
    """
    from ..orbits.sharkovskii import sharkovskii_sorted

    rows = []
    for path in cycle_files:
        ds = read_dataset(path)
        mubar, sigma = grid_point(ds)
        ok = ds["success"].values.astype(bool)
        periods = ds["period"].values
        ours = sharkovskii_sorted(sorted({int(p) for p in periods[ok]}))
        stable = set()
        for k in np.flatnonzero(ok):
            mult = ds["floquet_real"].values[k] + 1j * ds["floquet_imag"].values[k]
            mult = mult[np.isfinite(mult)]
            if mult.size and float(np.max(np.abs(mult))) < 1.0:
                stable.add(int(periods[k]))
        residual = ds["residual"].values
        solved = ds["solved_period"].values if "solved_period" in ds else periods
        failed = ~ok & np.isfinite(residual)
        near = sorted({int(q) for q in solved[failed & (residual <= PAPER_ACCEPT)]})
        cell = _paper_cell(mubar, sigma)
        paper = cell[0] if cell else ()
        # a point may have searched further than the rest (cycles.points)
        point_p_max = int(ds.attrs.get("cycles.param.p_max", p_max))
        searched = [p for p in paper if p <= point_p_max]
        rows.append(
            {
                "mubar": mubar,
                "sigma": sigma,
                "paper": _join(paper) + ("*" if cell and cell[1] else ""),
                "ours": _join(ours),
                "ours_stable": _join(sharkovskii_sorted(sorted(stable))),
                "confirmed": _join([p for p in paper if p in ours]),
                "not_found": _join([p for p in searched if p not in ours]),
                "not_searched": _join([p for p in paper if p > point_p_max]),
                "new": _join([p for p in ours if p not in paper]),
                "seeds": int(ok.size),
                "converged": int(ok.sum()),
                "near_paper_tol": _join(near),
                "best_failed_residual": float(residual[failed].min()) if failed.any() else "-",
                "closest_return": _returns(ds),
            }
        )
    rows.sort(key=lambda r: (r["mubar"], r["sigma"]))
    return rows


def _returns(ds) -> str:
    if "closest_return" not in ds:
        return "-"
    lags = ds["return_period"].values
    dist = ds["closest_return"].values
    return " ".join(f"{int(p)}:{d:.2g}" for p, d in zip(lags, dist, strict=True) if np.isfinite(d))


def write_table2_comparison(cycle_files, csv_path, p_max: int) -> list[dict]:
    """Write :func:`table2_comparison` as CSV; returns its rows."""
    rows = table2_comparison(cycle_files, p_max)
    fields = list(rows[0]) if rows else ["mubar", "sigma"]
    _atomic_csv(csv_path, rows, fields, "{:.3g}")
    return rows


def write_drag_table(comparison_path, csv_path, tex_path) -> list[dict]:
    """The local vs Rotne–Prager comparison as a table: one row per (mubar, sigma).

    Columns: mubar, sigma, then per drag model its phase (with the period
    when periodic) and the wall time per period [s]. Returns the rows.
    """
    ds = read_dataset(comparison_path)
    drags = [str(d) for d in ds["drag"].values]

    rows = []
    for j in range(ds.sizes["point"]):
        row = {"mubar": float(ds["mubar"].values[j]), "sigma": float(ds["sigma"].values[j])}
        for i, drag in enumerate(drags):
            row[f"phase_{drag}"] = phase_label(
                float(ds["phase_code"].values[i, j]), float(ds["period"].values[i, j])
            )
            row[f"wall_per_period_s_{drag}"] = float(ds["wall_time_per_period"].values[i, j])
        rows.append(row)
    _atomic_csv(csv_path, rows, list(rows[0]) if rows else ["mubar", "sigma"], "{:.4g}")
    n_beads = ds.attrs.get("spec.n_beads", "")
    lines = [
        f"% phases with local and Rotne-Prager drag, N = {n_beads}",
        r"\begin{tabular}{cc" + "c" * len(drags) + "}",
        r"\hline",
        r"$\bar\mu$ & $\sigma$ & " + " & ".join(d.replace("_", "--") for d in drags) + r" \\",
        r"\hline",
    ]
    for row in rows:
        mant, expo = f"{row['mubar']:.2e}".split("e")
        phases_ = " & ".join(row[f"phase_{d}"].replace("_", " ") for d in drags)
        lines.append(f"${mant}\\times10^{{{int(expo)}}}$ & {row['sigma']:g} & {phases_}" + r" \\")
    lines += [r"\hline", r"\end{tabular}", ""]
    _atomic_text(tex_path, "\n".join(lines))
    return rows


def phase_label(code: float, period: float) -> str:
    """The phase name of a ``phase_code`` (with its period when periodic), or ``failed``."""
    from ..dynamics.phases import PHASES

    if not np.isfinite(code) or code < 0:
        return "failed"
    name = PHASES[int(code)]
    return f"{name}-{int(period)}" if name == "periodic" else name


def write_profile_table(profile_path, csv_path, md_path) -> list[dict]:
    """The step profile (:func:`filsim.studies.profile.step_profile`'s file) as CSV and Markdown.

    One row per kernel (its time per call alone [us], calls per step attempt, ms per
    period and share of the period), then the rest of the step (step control) and the
    whole period. Returns the rows.
    """
    ds = read_dataset(profile_path)
    total = float(ds["cpu_time_per_period"])
    rows = []
    for c in ds["component"].values:
        row = ds.sel(component=c)
        calls = float(row["calls_per_attempt"])
        used = np.isfinite(calls)
        rows.append(
            {
                "kernel": str(c),
                "what": str(row["component_name"].values),
                "us_per_call": f"{float(row['time_per_call']):.3g}",
                "calls_per_attempt": f"{calls:.3g}" if used else "-",
                "ms_per_period": f"{float(row['time_per_period']):.3g}" if used else "-",
                "share": f"{float(row['share_of_period']):.2f}" if used else "-",
            }
        )
    control = float(ds["step_control_per_period"])
    rows.append(
        {
            "kernel": "step_control",
            "what": "the rest of the step: predictor, Newton's vector "
            "work, error norms, step and order control, history",
            "us_per_call": "-",
            "calls_per_attempt": "-",
            "ms_per_period": f"{control:.3g}",
            "share": f"{control / total:.2f}",
        }
    )
    rows.append(
        {
            "kernel": "period",
            "what": "one period (median CPU time)",
            "us_per_call": "-",
            "calls_per_attempt": "-",
            "ms_per_period": f"{total:.3g}",
            "share": "1.00",
        }
    )
    _atomic_csv(csv_path, rows, list(rows[0]))
    a = ds.attrs
    lines = [
        "# Where a step's time goes",
        "",
        f"From `{profile_path}`: {a['profile.method']} at rtol = atol = {a['profile.tol']:g}, "
        f"mubar {float(a['base.derived.mubar']):.3g}, sigma {float(a['base.flow.sigma']):g}, "
        f"N = {int(a['base.filament.n_beads'])}, one period from the state after "
        f"{int(a['profile.warm_periods'])} periods: {int(ds['period_n_steps'])} steps and "
        f"{int(ds['period_n_rejected'])} rejected, {float(ds['time_per_attempt']):.1f} us per "
        "attempt. Each kernel is timed alone (CPU time of one call, median of "
        f"{a['repeats']} loops of {int(a['profile.loops'])} calls); its share is its calls "
        "times that time over the period's CPU time, the rest of the step is what is left.",
        "",
        "| kernel | us per call | calls per attempt | ms per period | share |",
        "| --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        lines.append(
            f"| {r['what']} | {r['us_per_call']} | {r['calls_per_attempt']} | "
            f"{r['ms_per_period']} | {r['share']} |"
        )
    _atomic_text(md_path, "\n".join(lines) + "\n")
    return rows


def write_work_precision_table(bench_path, csv_path, md_path, targets=(1e-6, 1e-9)) -> list[dict]:
    """What an error costs: per work-precision case, method and error target, the
    cheapest CPU time per period among the tolerances whose error at ``T/2`` is within
    the target (:func:`filsim.studies.bench.work_precision`'s file), as CSV and Markdown.

    A row per case, method and target: ``cpu_ms`` [ms per period], the tolerance and
    the steps per period that gave it, and its ratio to the cheapest method of the case
    (empty where no tolerance of the ladder reached the target). Returns the rows.
    """
    ds = read_dataset(bench_path)
    cases = [str(c) for c in ds["case"].values]
    methods = [str(m) for m in ds["method"].values]
    tols = ds["tol"].values
    rows = []
    for target in targets:
        best: dict[tuple[str, str], tuple[float, float, int]] = {}
        for c in cases:
            for m in methods:
                sel = {"case": c, "method": m}
                err = ds["error_half"].sel(sel).values
                cpu = ds["cpu_time"].sel(sel).values
                ok = np.flatnonzero(np.isfinite(err) & (err <= target) & np.isfinite(cpu))
                if ok.size:
                    k = ok[np.argmin(cpu[ok])]
                    steps = int(ds["n_steps"].sel(sel).values[k])
                    best[c, m] = (1e3 * float(cpu[k]), float(tols[k]), steps)
        for c in cases:
            fastest = min((v[0] for (cc, _), v in best.items() if cc == c), default=np.nan)
            for m in methods:
                cpu_ms, tol, steps = best.get((c, m), (np.nan, np.nan, -1))
                rows.append(
                    {
                        "case": c,
                        "method": m,
                        "error_target": f"{target:g}",
                        "cpu_ms": f"{cpu_ms:.3g}" if np.isfinite(cpu_ms) else "",
                        "tol": f"{tol:g}" if np.isfinite(tol) else "",
                        "steps": str(steps) if steps >= 0 else "",
                        "ratio_to_fastest": f"{cpu_ms / fastest:.3g}"
                        if np.isfinite(cpu_ms)
                        else "",
                    }
                )
    _atomic_csv(csv_path, rows, list(rows[0]))
    lines = [
        "# What an error costs",
        "",
        f"From `{bench_path}`: for each case and method, the cheapest CPU time per period "
        f"(median of {ds.attrs.get('repeats', '?')} repeats) among the tolerances "
        f"{', '.join(f'{t:g}' for t in tols)} whose largest bead error at T/2 is within the "
        "target, with that tolerance; `-`: no tolerance of the ladder reached it.",
    ]
    for target in targets:
        lines += ["", f"Error at T/2 at most {target:g}: ms per period (tolerance)", ""]
        lines.append("| case | " + " | ".join(methods) + " |")
        lines.append("| --- |" + " --- |" * len(methods))
        for c in cases:
            cells = []
            for m in methods:
                r = next(
                    r
                    for r in rows
                    if r["case"] == c and r["method"] == m and r["error_target"] == f"{target:g}"
                )
                cells.append(f"{r['cpu_ms']} ({r['tol']})" if r["cpu_ms"] else "-")
            lines.append(f"| {c} | " + " | ".join(cells) + " |")
    _atomic_text(md_path, "\n".join(lines) + "\n")
    return rows


BRANCH_SUMMARY_FIELDS = (
    "sigma", "start_mubar", "start", "status", "branch", "period", "origin", "points",
    "mubar_low", "mubar_high", "rows", "grid_orbits", "stations", "stable_points",
    "bifurcations", "end",
)  # fmt: skip


def _stations_text(ds, b: int) -> str:
    """The branch's orbits converged at grid rows: ``mubar (stable | n unstable)``."""
    if "station_branch" not in ds or not ds.sizes.get("station", 0):
        return ""
    mine = np.flatnonzero(ds["station_branch"].values == b)
    return "; ".join(
        f"{float(ds['station_mubar'].values[k]):.4g} ("
        + ("stable" if int(ds["station_n_unstable"].values[k]) == 0
           else f"{int(ds['station_n_unstable'].values[k])} unstable")
        + ")"
        for k in mine
    )  # fmt: skip


def branch_summary_rows(branch_files) -> list[dict]:
    """One row per followed branch of each sigma column, and one per start not followed
    (``rule branches``, :func:`filsim.orbits.grid_branches.grid_branches_dataset`).

    A start is a grid row's period-1 orbit (``start_mubar``, and ``start``: its
    index in the row's cycle file). A branch row has its period and origin (the
    start's mubar and direction, or the period doubling it was switched from), its
    points, the mubar range it covered, the grid rows within that range (``rows``
    of the column's rows), the grid's followed orbits it passes (``grid_orbits``,
    mubar/cycle with the relative distance), its orbits converged at the grid rows it
    passed with their stability (``stations``), the fraction of its points that are stable, every
    bifurcation on it (kind, mubar, critical multiplier) and why it ended. A start
    not followed (the straight fixed point, a duplicate, an orbit on an earlier
    branch, no period-1 orbit in the column) has its reason as ``end``.
    """
    rows = []
    for path in branch_files:
        ds = read_dataset(path)
        sigma = float(ds.attrs["branches.sigma"])
        n_rows = len(str(ds.attrs["branches.grid_mubar"]).split(","))
        owner = ds["branch_start"].values if "branch_start" in ds else []
        point_branch = ds["point_branch"].values if ds.sizes.get("point", 0) else np.array([])
        for s in range(ds.sizes.get("start", 0)):
            status = str(ds["start_status"].values[s])
            cycle = int(ds["start_cycle"].values[s])
            start_mubar = float(ds["start_mubar"].values[s])
            mine = [b for b in range(ds.sizes.get("branch", 0)) if owner[b] == s]
            if not mine:
                rows.append(
                    {
                        "sigma": sigma,
                        "start_mubar": start_mubar,
                        "start": cycle,
                        "status": status,
                        "end": str(ds["start_reason"].values[s]) or status,
                    }
                )
            for b in mine:
                at = point_branch == b
                mubar = ds["mubar"].values[at]
                stable = ds["stable"].values[at].astype(bool)
                bifs = [
                    k for k in range(ds.sizes.get("bifurcation", 0))
                    if int(ds["bifurcation_branch"].values[k]) == b
                ]  # fmt: skip
                named = []
                for k in bifs:
                    mult = complex(
                        ds["bifurcation_multiplier_real"].values[k],
                        ds["bifurcation_multiplier_imag"].values[k],
                    )
                    text = _fmt_multipliers(np.array([mult]))
                    named.append(
                        f"{ds['bifurcation_kind'].values[k]} at "
                        f"{float(ds['bifurcation_mubar'].values[k]):.4g} ({text})"
                    )
                rows.append(
                    {
                        "sigma": sigma,
                        "start_mubar": start_mubar,
                        "start": cycle,
                        "status": status,
                        "branch": b,
                        "period": int(ds["branch_period"].values[b]),
                        "origin": str(ds["branch_origin"].values[b]),
                        "points": int(at.sum()),
                        "mubar_low": float(mubar.min()) if mubar.size else "",
                        "mubar_high": float(mubar.max()) if mubar.size else "",
                        "rows": f"{int(ds['branch_rows'].values[b])} of {n_rows}",
                        "grid_orbits": (
                            str(ds["branch_grid_orbits"].values[b])
                            if "branch_grid_orbits" in ds
                            else ""
                        ),
                        "stations": _stations_text(ds, b),
                        "stable_points": f"{stable.mean():.2f}" if stable.size else "",
                        "bifurcations": "; ".join(named),
                        "end": str(ds["branch_message"].values[b]),
                    }
                )
    rows.sort(key=lambda r: (r["sigma"], _nan_last(r["start_mubar"]), r["start"],
                             r.get("branch", -1)))  # fmt: skip
    return rows


def _nan_last(value: float) -> float:
    return math.inf if math.isnan(value) else value


def write_branch_summary(branch_files, csv_path) -> list[dict]:
    """Write :func:`branch_summary_rows` as CSV."""
    rows = branch_summary_rows(branch_files)
    _atomic_csv(csv_path, rows, list(BRANCH_SUMMARY_FIELDS), "{:.4g}")
    return rows
