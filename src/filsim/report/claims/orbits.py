"""Claims of sections III.A-B: periodic orbits (table II, figs. 2B, 3), Theta and chaos."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from ..ledger import (
    CONFIRMED,
    CONTRADICTED,
    NOT_CONFIRMED,
    PARTLY,
    Results,
    Untested,
    Verdict,
    file_label,
    fraction_status,
    g,
    parse_bool,
)
from ..table2_entries import CONFIRM_RESIDUAL
from .phases import _same, _span, _usable, phase_labels, run_conditions
from .registry import claim

# ==========================================================================
# III.A: periodic orbits of the stroboscopic map (table II, figure 2B)
# ==========================================================================


@dataclass
class Cell:
    """One table II cell: the paper's periods, ours (converged), and what was searched."""

    mubar: float
    sigma: float
    paper: list[int]
    ours: list[int]
    searched: set[int]  # the paper's periods that our search could have found
    classes: dict[int, str]  # the paper's period -> its class as the classification says
    shapes: dict[int, str]  # confirmed period -> 'straight', 'buckled' or both (classification)
    stable: dict[int, str]  # confirmed period -> 'yes', 'no' or '' (classification)


def _ints(text: str) -> list[int]:
    return [int(t) for t in re.findall(r"\d+", str(text))]


CLASSES = ("confirmed", "shorter_period", "near_return", "no_near_return", "not_searched")


def _class_name(text: str) -> str:
    name = re.sub(r"[\s-]+", "_", str(text).strip().lower())
    for cls in CLASSES:
        if name.startswith(cls) or name.startswith(cls.replace("_period", "")):
            return cls
    if name.startswith("converged_to_a_shorter") or name.startswith("shorter"):
        return "shorter_period"
    raise Untested(f"unknown table II class {text!r}")


def table2_cells(r: Results) -> tuple[list[Cell], str]:
    """Table II cell by cell: from the per-entry classification if present, else the comparison."""
    if r.has("table2_classes"):
        cells: dict[tuple[float, float], Cell] = {}
        for row in r.table("table2_classes"):
            key = (float(row["mubar"]), float(row["sigma"]))
            cell = cells.setdefault(key, Cell(*key, [], [], set(), {}, {}, {}))
            period, cls = int(float(row["period"])), _class_name(row["class"])
            if parse_bool(row.first("in_paper", "paper")):
                cell.paper.append(period)
                cell.classes[period] = row["class"].strip()
                if cls != "not_searched":
                    cell.searched.add(period)
            if cls == "confirmed":
                cell.ours.append(period)
                cell.shapes[period] = row.get("shape", "")
                cell.stable[period] = row.get("stable", "").strip().lower()
        out = list(cells.values())
        source = f"per-entry classification (confirmed at residual <= {CONFIRM_RESIDUAL:g})"
    else:
        out = []
        for row in r.table("table2"):
            paper = _ints(row["paper"])
            out.append(
                Cell(
                    float(row["mubar"]),
                    float(row["sigma"]),
                    paper,
                    _ints(row["ours"]),
                    set(paper) - set(_ints(row["not_searched"])),
                    {},
                    {},
                    {},
                )
            )
        source = "table II comparison"
    return out, f"{source}; {_cycles_conditions(r)}"


def _cycles_conditions(r: Results) -> str:
    files = r.datasets("cycles") if r.has("cycles") else []
    if not files:
        return "search settings not read"
    p_max = [int(ds.attrs.get("cycles.param.p_max", 0)) for ds in files]
    seeds = [int(ds.attrs.get("cycles.param.max_per_period", 0)) for ds in files]
    a = files[0].attrs
    return (
        f"{len(files)} cells, periods up to {_span(p_max, '{:d}')}, {_span(seeds, '{:d}')} "
        f"seeds per period, residual tol {a.get('cycles.param.tol', '?')}, map rtol "
        f"{a.get('cycles.param.rtol', '?')}, {a.get('cycles.n_strobes', '?')} period ends searched "
        f"(first cell), N = {a.get('filament.n_beads', '?')}"
    )


MANY = 2  # distinct periods in a cell that count as "many orbits"


@claim(
    "many-orbits",
    "Sec. III.A ('for any fixed value of mubar and sigma we obtain many periodic orbits'); "
    "Table II",
    "The stroboscopic map has many periodic orbits at every point of the grid.",
    criterion=f"Cells with at least {MANY} distinct converged periods: every cell: confirmed; "
    "some: partly confirmed; none: not confirmed.",
    test_by="rule table2",
)
def _many_orbits(r: Results) -> Verdict:
    cells, cond = table2_cells(r)
    if not cells:
        raise Untested("table II has no cell")
    hits = sum(len(set(c.ours)) >= MANY for c in cells)
    empty = sum(not c.ours for c in cells)
    return Verdict(
        fraction_status(hits, len(cells)),
        f"{hits} of {len(cells)} cells with >= {MANY} distinct periods; {empty} cells with none",
        cond,
        "the count depends on how deep and with how many seeds each cell is searched.",
    )


def _period_class(lo: int, hi: int | None, label: str):
    """A claim on table II's entries of periods ``lo``..``hi``, aggregated over the cells."""

    def judge(r: Results) -> Verdict:
        cells, cond = table2_cells(r)
        entries = [(c, p) for c in cells for p in c.paper if p >= lo and (hi is None or p <= hi)]
        if not entries:
            raise Untested(f"table II lists no entry of period {label}")
        found = sum(p in c.ours for c, p in entries)
        searched = sum(p in c.searched for c, p in entries)
        by_class: dict[str, int] = {}
        for c, p in entries:
            cls = c.classes.get(p) or (
                "confirmed" if p in c.ours else "not found" if p in c.searched else "not searched"
            )
            by_class[cls] = by_class.get(cls, 0) + 1
        measured = f"{found} of {len(entries)} entries confirmed; " + ", ".join(
            f"{k} {v}" for k, v in sorted(by_class.items())
        )
        straight = sum("straight" == c.shapes.get(p) for c, p in entries if p in c.ours)
        if straight:
            measured += f" ({straight} confirmed by the straight fixed point alone)"
        if searched == 0:
            raise Untested(f"none of the {len(entries)} entries of period {label} was searched")
        if found == len(entries):
            status = CONFIRMED
        elif found:
            status = PARTLY
        else:
            status = NOT_CONFIRMED
        why = f"{searched} of {len(entries)} entries searched, {found} converged to residual tol"
        if searched < len(entries):
            why += f"; {len(entries) - searched} lie beyond the searched periods"
        return Verdict(status, measured, cond, why + ".")

    return judge


for _lo, _hi, _label, _id in (
    (1, 1, "1", "table2-period1"),
    (2, 2, "2", "table2-period2"),
    (3, 3, "3", "table2-period3"),
    (4, 12, "4-12", "table2-period4-12"),
    (13, None, "13 and above", "table2-period13plus"),
):
    claim(
        _id,
        "Table II; Sec. III.A",
        f"Table II's orbits of period {_label} exist (the paper lists them at a residual of "
        "2e-2, minimal periods not checked).",
        criterion=f"Entries of period {_label} that our search converges (minimal period, our "
        "residual tolerance): all: confirmed; some: partly confirmed; none of those searched: "
        "not confirmed; none searched: untested.",
        test_by=f"rule cycles searching periods {_label}",
    )(_period_class(_lo, _hi, _label))


@claim(
    "leading-period",
    "Fig. 2B; Sec. III.A ('we do find orbits of period three')",
    "The leading period in Sharkovskii's order at each point is that of figure 2B (the first "
    "of table II's periods in that order).",
    criterion="Cells whose leading period (ours) equals the paper's, among the cells whose "
    "paper leading period was searched: all, with every cell searched: confirmed; some: partly "
    "confirmed; none: not confirmed.",
    test_by="rule table2 with periods up to each cell's leading period searched",
)
def _leading(r: Results) -> Verdict:
    from ...orbits.sharkovskii import leading_period

    cells, cond = table2_cells(r)
    searched = [c for c in cells if c.paper and leading_period(c.paper) in c.searched]
    if not searched:
        raise Untested("no cell was searched up to its paper leading period")
    match = [c for c in searched if leading_period(c.ours) == leading_period(c.paper)]
    earlier = [c for c in searched if c.ours and leading_period(c.ours) not in c.paper]
    if len(match) == len(searched) == len(cells):
        status = CONFIRMED
    else:
        status = PARTLY if match else NOT_CONFIRMED
    return Verdict(
        status,
        f"{len(match)} of {len(searched)} searched cells match ({len(cells)} cells); "
        f"{len(earlier)} cells lead with a period the paper does not list",
        cond,
        "a cell counts as searched when the paper's leading period is within its search.",
    )


FIG3 = (1.0, 1.67e6)  # the figure's caption; the text says mubar 1.6e6
FIG3_TEXT = (1.0, 1.6e6)


def _period3_in(ds) -> tuple[bool, str]:
    ok = ds["success"].values.astype(bool)
    period = ds["period"].values
    solved = ds["solved_period"].values if "solved_period" in ds else period
    tried = solved == 3
    into = sorted({int(p) for p in period[tried & ok]})
    text = (
        f"{int(tried.sum())} period-3 seeds, {int((tried & ok).sum())} converged"
        + (f" (minimal periods {into})" if into else "")
        + f"; converged periods {sorted({int(p) for p in period[ok]}) or 'none'}"
        + f"; periods up to {ds.attrs.get('cycles.param.p_max', '?')}"
    )
    return bool(np.any(ok & (period == 3))), text


@claim(
    "fig3-period3",
    "Fig. 3A-B (sigma 1, mubar 1.67e6; text: 1.6e6); Sec. III.B",
    "At sigma 1, mubar 1.67e6 the stroboscopic map has a period-3 orbit.",
    criterion="Converged orbits of minimal period 3 in the cycle search at that point (and at "
    "1.6e6 where searched): one: confirmed; period 3 searched and none: not confirmed.",
    test_by="rule cycles at sigma 1, mubar 1.67e6 (a grid point of the paper config)",
)
def _fig3(r: Results) -> Verdict:
    ds = r.dataset("cycles_point", *FIG3)
    found, text = _period3_in(ds)
    measured = f"mubar 1.67e6: {text}"
    if r.has("cycles_point", *FIG3_TEXT):
        found_text, text2 = _period3_in(r.dataset("cycles_point", *FIG3_TEXT))
        found = found or found_text
        measured += f"; mubar 1.6e6: {text2}"
    if int(ds.attrs.get("cycles.param.p_max", 0)) < 3 and not found:
        raise Untested("the search at sigma 1, mubar 1.67e6 stops below period 3")
    why = (
        "a period-3 orbit converged."
        if found
        else "no period-3 seed converged to a period-3 orbit."
    )
    if r.has("continuation"):
        cont = r.dataset("continuation")
        lo, hi = (
            cont.attrs.get("continuation.end_low", ""),
            cont.attrs.get("continuation.end_high", ""),
        )
        seeded_here = f"sigma{file_label(FIG3[0])}/mubar{file_label(FIG3[1])}" in str(
            cont.attrs.get("run_file", "")
        )
        if str(lo) != "" and seeded_here:
            why += (
                f" A period-{cont.attrs.get('continuation.period', '?')} orbit followed in mubar "
                f"ends between {g(lo, 5)} and {g(hi, 5)}."
            )
    cond = (
        f"residual tol {ds.attrs.get('cycles.param.tol', '?')}, map rtol "
        f"{ds.attrs.get('cycles.param.rtol', '?')}, "
        f"{ds.attrs.get('cycles.param.max_per_period', '?')} seeds per period, "
        f"{ds.attrs.get('cycles.n_strobes', '?')} period ends searched, "
        f"N = {ds.attrs.get('filament.n_beads', '?')}"
    )
    return Verdict(CONFIRMED if found else NOT_CONFIRMED, measured, cond, why)


THETA_POINT = (0.75, 3.35e5)


@claim(
    "fig3c-theta-period3",
    "Fig. 3C; Sec. III.B (sigma 0.75, mubar 3.35e5)",
    "At sigma 0.75, mubar 3.35e5 Theta has period 3 at late times.",
    criterion="The run's Theta period after the transient (the phase classification's "
    "theta_period, tolerance relative to pi): 3, with a robust label where robustness is "
    "known: confirmed; 3 but the label not robust: partly confirmed; another period or none: "
    "not confirmed.",
    test_by="rule phases at sigma 0.75, mubar 3.35e5 (a grid point of the paper config)",
)
def _fig3c(r: Results) -> Verdict:
    ds = r.dataset("phase_point", *THETA_POINT)
    theta_p = int(ds["theta_period"].values)
    shape = f"{ds['phase'].values} (period {int(ds['period'].values)})"
    robust = None
    if r.has("phase_robustness"):
        rows = [
            row
            for row in r.table("phase_robustness")
            if _same(float(row["mubar"]), THETA_POINT[1])
            and _same(float(row["sigma"]), THETA_POINT[0])
        ]
        robust = parse_bool(rows[0].first("agree", "robust")) if rows else None
    if theta_p == 3:
        status = PARTLY if robust is False else CONFIRMED
    else:
        status = NOT_CONFIRMED
    a = ds.attrs
    cond = (
        f"{a.get('run_periods', '?')} periods, transient {a.get('phases.transient', '?')}, "
        f"tol {a.get('phases.tol', '?')} (Theta: relative to pi); {run_conditions(r, *THETA_POINT)}"
    )
    why = {
        True: "the label agrees across the robustness runs.",
        False: "the robustness runs disagree (integrator, tolerance, N or run length changes it).",
        None: "robustness to integrator, tolerance, N and run length is not tested.",
    }[robust]
    return Verdict(
        status,
        f"Theta period {theta_p or 'none'} (residual "
        f"{g(float(ds['theta_residual'].values), 2)}); shape {shape}",
        cond,
        why,
    )


@claim(
    "period3-both",
    "Sec. III.B ('existence of period three solutions for both the evolution equations and "
    "the stroboscopic map')",
    "Period 3 appears both in the dynamics (a period-3 phase) and as a periodic orbit of the "
    "stroboscopic map.",
    criterion="A grid point labelled periodic with period 3, and a converged orbit of minimal "
    "period 3 in some cell: both: confirmed; one: partly confirmed; neither: not confirmed.",
    test_by="rules phase_diagram and cycles",
)
def _period3_both(r: Results) -> Verdict:
    labels, cond = phase_labels(r)
    dyn = [
        p for p in _usable(labels) if p.phase in ("periodic", "complex_transient") and p.period == 3
    ]
    maps = []
    for ds in r.datasets("cycles"):
        ok = ds["success"].values.astype(bool)
        if np.any(ok & (ds["period"].values == 3)):
            maps.append((float(ds.attrs["flow.sigma"]), float(ds.attrs["derived.mubar"])))
    status = CONFIRMED if dyn and maps else PARTLY if dyn or maps else NOT_CONFIRMED
    fmt = ", ".join
    return Verdict(
        status,
        f"dynamics: {len(dyn)} points ({fmt(f'{p.sigma:g}/{g(p.mubar)}' for p in dyn) or 'none'}); "
        f"map: {len(maps)} cells ({fmt(f'{s:g}/{g(m)}' for s, m in maps) or 'none'}) (sigma/mubar)",
        cond + "; " + _cycles_conditions(r),
        "the map's orbits are searched only up to each cell's longest period.",
    )


def _distinct_orbits(ds) -> list[tuple[int, np.ndarray]]:
    """(period, |multipliers| sorted) per distinct converged orbit of one cell.

    Two converged attempts of the same period whose multiplier moduli agree to
    1e-3 count as one orbit (several seeds often converge to the same one).
    """
    ok = ds["success"].values.astype(bool)
    mult = np.abs(ds["floquet_real"].values + 1j * ds["floquet_imag"].values)
    orbits: list[tuple[int, np.ndarray]] = []
    for k in np.flatnonzero(ok):
        m = np.sort(mult[k][np.isfinite(mult[k])])[::-1]
        p = int(ds["period"].values[k])
        if not m.size:
            continue
        if any(
            p == q and n.size == m.size and np.allclose(n, m, rtol=1e-3, atol=0) for q, n in orbits
        ):
            continue
        orbits.append((p, m))
    return orbits


MARGINAL = 1e-3  # |multiplier| within this of 1: neutral (e.g. a straight filament's orientation)


@claim(
    "orbits-unstable",
    "Sec. III.A ('most of them are not stable and do not appear in the solution')",
    "Most periodic orbits of the map are unstable and so absent from the long-time dynamics.",
    criterion="Confirmed orbits that are unstable: from table II's entries where classified "
    "(one orbit per cell and period, the straight family's multiplier 1 left out), else the "
    f"distinct converged orbits of the cycle files with a multiplier of modulus above 1 + "
    f"{MARGINAL:g} (closer to 1 counts as marginal). More than half: confirmed; some: partly "
    "confirmed; none: not confirmed.",
    test_by="rule cycles with Floquet multipliers",
)
def _unstable(r: Results) -> Verdict:
    if r.has("table2_classes"):
        cells, cond = table2_cells(r)
        known = [s for c in cells for s in c.stable.values() if s in ("yes", "no")]
        total, unstable = len(known), known.count("no")
        measured = f"{unstable} of {total} confirmed entries (cell, period) unstable"
    else:
        orbits = [o for ds in r.datasets("cycles") for o in _distinct_orbits(ds)]
        total = len(orbits)
        unstable = sum(float(m[0]) > 1.0 + MARGINAL for _, m in orbits)
        near = sum(abs(float(m[0]) - 1.0) <= MARGINAL for _, m in orbits)
        measured = (
            f"{unstable} of {total} distinct orbits unstable; {near} marginal (leading "
            f"multiplier within {MARGINAL:g} of 1)"
        )
        cond = _cycles_conditions(r)
    if not total:
        raise Untested("no converged orbit with Floquet multipliers")
    if unstable * 2 > total:
        status = CONFIRMED
    else:
        status = PARTLY if unstable else NOT_CONFIRMED
    return Verdict(
        status,
        measured,
        cond,
        "seeds come from the trajectory's near returns, which favours orbits the dynamics "
        "visits, so the unstable share found is a lower bound of the map's.",
    )


# ==========================================================================
# III.B: the Theta map and its bifurcation diagram (figure 4)
# ==========================================================================

THETA_TOL = 1e-2  # Theta returns within THETA_TOL * pi count as a period (as the phases' tol)
BIFURCATION_SIGMA = 0.75


def theta_periods(r: Results) -> tuple[np.ndarray, np.ndarray, str]:
    """mubar values and Theta's minimal period at each (0: none found), merged over files."""
    from ...dynamics.periods import detect_period

    files = r.paths("theta", BIFURCATION_SIGMA)
    if not files:
        raise Untested(f"{r.shown('theta', BIFURCATION_SIGMA)} is missing")
    mubars, periods, keep = [], [], []
    for path in files:
        ds = r.dataset("theta", path=path)
        for j, m in enumerate(ds["mubar"].values):
            theta = ds["theta"].values[j]
            theta = theta[np.isfinite(theta)]
            keep.append(theta.size)
            found = detect_period(
                theta, tol=THETA_TOL, max_period=max(theta.size // 2, 1), scale=math.pi
            )
            mubars.append(float(m))
            periods.append(found.period)
    order = np.argsort(mubars)
    mubars, periods = np.array(mubars)[order], np.array(periods)[order]
    ds0 = r.dataset("theta", path=files[0])
    cond = (
        f"sigma {BIFURCATION_SIGMA:g}, {mubars.size} mubar values {_span(mubars)}, "
        f"{_span(keep, '{:d}')} period ends each after a transient of "
        f"{ds0.attrs.get('transient', '?')}, Theta tol {THETA_TOL:g} pi; {run_conditions(r)}"
    )
    return mubars, periods, cond


@claim(
    "bifurcation-sequence",
    "Fig. 4; Sec. III.B ('We find period two, period four and period three solutions and also "
    "chaotic ones')",
    "Theta's bifurcation diagram at sigma 0.75 shows periods 2, 4 and 3 and chaos, with "
    "isolated windows of periodic behaviour at high mubar.",
    criterion="Theta's minimal period at each mubar of the diagram: periods 2, 3, 4 and "
    "aperiodic values all present, with a periodic value between two aperiodic ones: "
    "confirmed; two or more of the four kinds: partly confirmed; fewer: not confirmed. "
    "Depends on the mubar resolution.",
    test_by="rule bifurcation at sigma 0.75",
)
def _bifurcation(r: Results) -> Verdict:
    mubars, periods, cond = theta_periods(r)
    kinds = {"period 2": 2 in periods, "period 3": 3 in periods, "period 4": 4 in periods}
    kinds["aperiodic"] = bool(np.any(periods == 0))
    window = any(
        periods[k] > 0 and np.any(periods[:k] == 0) and np.any(periods[k + 1 :] == 0)
        for k in range(periods.size)
    )
    present = sum(kinds.values())
    if present == 4 and window:
        status = CONFIRMED
    else:
        status = PARTLY if present >= 2 else NOT_CONFIRMED
    counts = {int(p): int(np.sum(periods == p)) for p in np.unique(periods)}
    measured = ", ".join(
        f"{'aperiodic' if p == 0 else f'period {p}'}: {n}" for p, n in counts.items()
    )
    if 3 in periods:
        measured += f"; period 3 at mubar {', '.join(g(m) for m in mubars[periods == 3])}"
    missing = [k for k, v in kinds.items() if not v]
    why = (
        f"{present} of the 4 kinds found"
        + (f" (missing: {', '.join(missing)})" if missing else "")
        + (
            "; a periodic window lies inside the aperiodic range"
            if window
            else "; no periodic window between aperiodic values"
        )
        + "."
    )
    return Verdict(status, measured, cond, why)


LYAPUNOV_SIGMAS = 2.0  # an exponent counts as positive when exponent - 2 stderr > 0


@claim(
    "shape-chaos",
    "abstract; Conclusion ('the shape of the filament is spatiotemporally chaotic')",
    "In the complex phase the shape dynamics is chaotic: the period map has a positive "
    "Lyapunov exponent.",
    criterion=f"Lyapunov exponents of the period map at the points labelled complex (those with "
    f"a standard error): exponent - {LYAPUNOV_SIGMAS:g} stderr > 0 at every one: confirmed; at "
    "some: partly confirmed; at none, with some clearly negative: contradicted; otherwise: not "
    "confirmed.",
    test_by="rule phases with phases.lyapunov_periods > 0",
)
def _shape_chaos(r: Results) -> Verdict:
    points = r.datasets("phase_points")
    complex_ = [ds for ds in points if str(ds["phase"].values) == "complex"]
    if not complex_:
        return Verdict(
            NOT_CONFIRMED,
            "no point labelled complex",
            f"{len(points)} points",
            "there is no complex point to test.",
        )
    lam = np.array([float(ds["lyapunov_exponent"].values) for ds in complex_])
    err = np.array([float(ds["lyapunov_stderr"].values) for ds in complex_])
    # an exponent without its error cannot be called clearly positive or negative
    known = np.isfinite(lam) & np.isfinite(err)
    if not known.any():
        raise Untested("the phase files carry no Lyapunov exponent with a standard error")
    lam, err = lam[known], err[known]
    positive = int(np.sum(lam - LYAPUNOV_SIGMAS * err > 0))
    negative = int(np.sum(lam + LYAPUNOV_SIGMAS * err < 0))
    if positive == len(lam):
        status = CONFIRMED
    elif positive:
        status = PARTLY
    else:
        status = CONTRADICTED if negative else NOT_CONFIRMED
    a = complex_[0].attrs
    return Verdict(
        status,
        f"{positive} of {len(lam)} complex points with an error positive; exponents "
        f"{g(np.nanmin(lam))} to "
        f"{g(np.nanmax(lam))} per period (median stderr {g(np.median(err), 2)})",
        f"two-trajectory estimate over the run's last periods; {a.get('run_periods', '?')} periods "
        f"per run; {run_conditions(r)}",
        f"{negative} complex points have a clearly negative exponent.",
    )
