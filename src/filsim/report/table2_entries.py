"""Table II entry by entry: every period the paper lists at a cell, and every period
confirmed here that it does not, classified with its evidence (:func:`classify_table2`).

The period-1 entries say also whether the straight fixed point matches them, from
the per-cell straight-chain files (:mod:`filsim.orbits.straight`), so that the
classification counts the straight fixed point and buckled period-1 orbits apart.
"""

from __future__ import annotations

import numpy as np

from ..orbits.stages import PAPER_ACCEPT
from .tables import _atomic_csv, _atomic_text, _fmt_multipliers, _paper_cell

CONFIRMED = "confirmed"
SHORTER = "converged to a shorter period"
NEAR_RETURN = "near return only"
NO_NEAR_RETURN = "no near return"
NOT_SEARCHED = "not searched"
ENTRY_CLASSES = (CONFIRMED, SHORTER, NEAR_RETURN, NO_NEAR_RETURN, NOT_SEARCHED)

# an orbit counts as confirmed at this relative residual |F|/|X| (the search's
# default tolerance), with its minimal period
CONFIRM_RESIDUAL = 1e-9
# a period-1 orbit is the straight filament when no turning angle exceeds this
# [rad]: the straight fixed point converges to angles of the order of the
# residual 1e-9, a buckled shape bends by far more
STRAIGHT_ANGLE = 1e-6
# the family of straight fixed points over the orientation has a multiplier 1;
# it is left out of a straight orbit's stability when this close to 1
FAMILY_MULTIPLIER_TOL = 1e-6


def _searched_periods(ds, p_max: int) -> tuple[int, set[int] | None]:
    """The file's ``p_max`` and the periods it restricted its seeds to (None: all)."""
    point_p_max = int(ds.attrs.get("cycles.param.p_max", p_max))
    only = ds.attrs.get("cycles.param.periods", "")
    if isinstance(only, str):
        wanted = {int(v) for v in only.split(",") if v.strip()} if only.strip() else None
    else:
        wanted = {int(v) for v in np.atleast_1d(only)}
    return point_p_max, wanted


def _multipliers(ds, k) -> np.ndarray:
    mult = ds["floquet_real"].values[k] + 1j * ds["floquet_imag"].values[k]
    return mult[np.isfinite(mult)]


def _turning_angle_max(ds, k) -> float | None:
    """Largest |turning angle| of orbit ``k`` [rad], None without the filament layout."""
    if "curvature" not in ds or "derived.rest_length" not in ds.attrs:
        return None
    kappa = ds["curvature"].values[k]
    kappa = kappa[np.isfinite(kappa)]
    return (
        float(np.max(np.abs(kappa))) * float(ds.attrs["derived.rest_length"])
        if kappa.size
        else None
    )


def _stable(mult, straight: bool) -> bool | None:
    if not mult.size:
        return None
    if straight:
        family = int(np.argmin(np.abs(mult - 1.0)))
        if abs(mult[family] - 1.0) <= FAMILY_MULTIPLIER_TOL:
            mult = np.delete(mult, family)
        if not mult.size:
            return None
    return bool(np.max(np.abs(mult)) < 1.0)


def _returns_of(ds) -> dict[int, float]:
    if "closest_return" not in ds:
        return {}
    return {
        int(p): float(d)
        for p, d in zip(ds["return_period"].values, ds["closest_return"].values, strict=True)
        if np.isfinite(d)
    }


def _classify(ds, period: int, p_max: int, returns) -> dict:
    """The class of period ``period`` at one cell's cycle file, with its evidence."""
    ok = ds["success"].values.astype(bool)
    minimal = ds["period"].values.astype(int)
    solved = ds["solved_period"].values.astype(int) if "solved_period" in ds else minimal
    residual = ds["residual"].values
    point_p_max, wanted = _searched_periods(ds, p_max)
    entry = {
        "class": "",
        "shape": "",
        "residual": "-",
        "multipliers": "-",
        "stable": "",
        "converged_to": "",
        "closest_return": returns.get(period, "-"),
        "best_failed_residual": "-",
        "attempts": int(np.sum(solved == period)),
        "evidence": "",
    }
    found = np.flatnonzero(ok & (minimal == period) & (residual <= CONFIRM_RESIDUAL))
    if found.size:
        best = found[int(np.argmin(residual[found]))]
        shapes = []
        for k in found:
            angle = _turning_angle_max(ds, k)
            if angle is not None:
                shapes.append("straight" if angle <= STRAIGHT_ANGLE else "buckled")
        shape = "+".join(s for s in ("straight", "buckled") if s in shapes)
        straight_best = shape.startswith("straight") and (
            (_turning_angle_max(ds, best) or 0.0) <= STRAIGHT_ANGLE
        )
        mult = _multipliers(ds, best)
        stable = _stable(mult, straight_best)
        entry.update(
            {
                "class": CONFIRMED,
                "shape": shape,
                "residual": float(residual[best]),
                "multipliers": _fmt_multipliers(mult),
                "stable": "" if stable is None else ("yes" if stable else "no"),
            }
        )
        entry["evidence"] = f"residual {residual[best]:.1e}, multipliers {entry['multipliers']}"
        if shape:
            entry["evidence"] += f", {shape}"
        return entry
    shorter = sorted({int(d) for d in minimal[ok & (solved == period) & (minimal < period)]})
    if shorter:
        entry["class"] = SHORTER
        entry["converged_to"] = " ".join(str(d) for d in shorter)
        entry["evidence"] = f"solved for {period}, minimal period {entry['converged_to']}"
        return entry
    if period > point_p_max or (wanted is not None and period not in wanted):
        entry["class"] = NOT_SEARCHED
        why = f"above p_max {point_p_max}" if period > point_p_max else "not in periods"
        entry["evidence"] = why
        return entry
    # a solve that met a looser tolerance than CONFIRM_RESIDUAL counts as failed here
    failed = (~ok | (residual > CONFIRM_RESIDUAL)) & (solved == period) & np.isfinite(residual)
    near_miss = ""
    if failed.any():
        k = int(np.flatnonzero(failed)[np.argmin(residual[failed])])
        entry["best_failed_residual"] = float(residual[k])
        mult = _multipliers(ds, k)
        if mult.size:  # the search's near-miss multipliers (`near_miss_floquet`)
            entry["multipliers"] = _fmt_multipliers(mult)
            near_miss = f", multipliers there {entry['multipliers']}"
    close = returns.get(period)
    # without a recorded closest return, an attempt that ended below the
    # acceptance stands for a near return
    near = (
        close < PAPER_ACCEPT
        if close is not None
        else (failed.any() and entry["best_failed_residual"] <= PAPER_ACCEPT)
    )
    tried = (
        f"best residual {entry['best_failed_residual']:.1e}{near_miss}"
        if failed.any()
        else "no seed solved"
    )
    seen = f"closest return {close:.2g}" if close is not None else "no closest return recorded"
    entry["class"] = NEAR_RETURN if near else NO_NEAR_RETURN
    entry["evidence"] = f"{seen}; {tried}"
    return entry


def classify_table2(cycle_files, p_max: int, straight_files=()) -> list[dict]:
    """Every entry of table II classified, one row per (mubar, sigma, period).

    The entries are the periods the paper lists at each cell and the periods
    of orbits confirmed here that it does not list (``in_paper`` 0). Classes
    (:data:`ENTRY_CLASSES`), tested in this order:

    * ``confirmed``: an orbit of minimal period ``p`` converged to a relative
      residual of at most :data:`CONFIRM_RESIDUAL`; evidence: its residual and
      leading multipliers, ``stable``, and for the filament ``shape``
      (``straight``, ``buckled`` or both), the straight fixed point being told
      from a buckled period-1 orbit by :data:`STRAIGHT_ANGLE` (its stability
      leaves out the family's multiplier 1);
    * ``converged to a shorter period``: a period-``p`` solve converged to an
      orbit of a proper divisor (``converged_to``);
    * ``not searched``: ``p`` above the cell's ``p_max`` or outside its
      ``periods``;
    * ``near return only``: the trajectory's closest return after ``p``
      periods (the paper's norm) is below :data:`PAPER_ACCEPT` = 2e-2, the
      acceptance of the authors' public code (FlexibleFilament; the paper's
      text does not give it), but Newton did not converge
      (``best_failed_residual``, or no seed solved); a file without closest
      returns counts a failed attempt below 2e-2 instead;
    * ``no near return``: searched, and neither.

    A near return's or a searched entry's evidence has its best failed
    residual, and the leading multipliers there where the search computed
    them (``near_miss_floquet``; column ``multipliers``).

    ``straight_files``: the cells' straight fixed points
    (:func:`filsim.orbits.straight.straight_to_file`). A period-1 entry then states
    them (column ``straight``), and one that no buckled period-1 orbit confirmed is
    ``confirmed`` by the straight fixed point (shape ``straight``) wherever the
    straight chain held over a period at some orientation, its stability that of
    any orientation, its multipliers the flow-aligned chain's; the search's
    evidence stays in ``evidence``.
    """
    from ..io import grid_point, read_dataset
    from ..orbits.straight import straight_summary
    from ..scene import grid_label

    straight = {}
    for path in straight_files:
        ds = read_dataset(path)
        straight[tuple(grid_label(v) for v in grid_point(ds))] = straight_summary(ds)
    rows = []
    for path in cycle_files:
        ds = read_dataset(path)
        mubar, sigma = float(ds.attrs["derived.mubar"]), float(ds.attrs["flow.sigma"])
        cell = _paper_cell(mubar, sigma)
        paper = cell[0] if cell else ()
        ok = ds["success"].values.astype(bool)
        residual = ds["residual"].values
        ours = sorted({int(p) for p in ds["period"].values[ok & (residual <= CONFIRM_RESIDUAL)]})
        returns = _returns_of(ds)
        for period in [*paper, *[p for p in ours if p not in paper]]:
            row = {
                "mubar": mubar,
                "sigma": sigma,
                "period": int(period),
                "in_paper": int(period in paper),
                "paper_star": int(bool(cell and cell[1])),
            }
            row.update(_classify(ds, int(period), p_max, returns))
            row["straight"] = ""
            if period == 1 and straight:
                key = (grid_label(mubar), grid_label(sigma))
                if key not in straight:
                    raise ValueError(
                        f"no straight fixed point file for mubar {mubar:g}, sigma {sigma:g}"
                    )
                _with_straight(row, straight[key])
            rows.append(row)
    rows.sort(key=lambda r: (r["mubar"], r["sigma"], r["period"]))
    return rows


def _with_straight(row: dict, summary: dict) -> None:
    """A period-1 entry with the straight fixed point's evidence (:func:`classify_table2`)."""
    row["straight"] = summary["straight"]
    if row["class"] == CONFIRMED or not summary["held"]:
        return
    searched = row["evidence"]
    row.update(
        {
            "class": CONFIRMED,
            "shape": "straight",
            "residual": summary["residual"],
            "multipliers": _fmt_multipliers(summary["multipliers"]),
            "stable": summary["stable"],
            "evidence": (
                f"straight fixed point, residual {summary['residual']:.1e}: "
                f"{summary['straight']}; search: {searched}"
            ),
        }
    )


def entry_class_counts(rows) -> list[dict]:
    """Entries per class, the paper's and the new ones apart; period 1 by shape.

    A confirmed period-1 entry counts as ``confirmed, straight fixed point``
    when only the straight filament matched it and as ``confirmed, buckled``
    when a buckled period-1 orbit did.
    """
    counts: dict[tuple[str, int], int] = {}
    for row in rows:
        name = row["class"]
        if name == CONFIRMED and row["period"] == 1 and row["shape"]:
            name += ", buckled" if "buckled" in row["shape"] else ", straight fixed point"
        key = (name, row["in_paper"])
        counts[key] = counts.get(key, 0) + 1
    names = []
    for name in ENTRY_CLASSES:
        if name == CONFIRMED:
            names += [CONFIRMED, f"{CONFIRMED}, straight fixed point", f"{CONFIRMED}, buckled"]
        else:
            names.append(name)
    return [
        {"class": name, "paper": counts.get((name, 1), 0), "new": counts.get((name, 0), 0)}
        for name in names
    ]


ENTRY_FIELDS = (
    "mubar", "sigma", "period", "in_paper", "paper_star", "class", "shape", "residual",
    "multipliers", "stable", "converged_to", "closest_return", "best_failed_residual",
    "attempts", "straight", "evidence",
)  # fmt: skip


def write_table2_entries(
    cycle_files, csv_path, tex_path, counts_path, p_max: int, straight_files=()
) -> list[dict]:
    """Write :func:`classify_table2` as CSV and LaTeX, and the class counts as CSV."""
    rows = classify_table2(cycle_files, p_max, straight_files)
    _atomic_csv(csv_path, rows, list(ENTRY_FIELDS), "{:.3g}")
    counts = entry_class_counts(rows)
    _atomic_csv(counts_path, counts, ["class", "paper", "new"])
    lines = [
        "% every entry of table II classified; a near return is a closest return below 2e-2,",
        "% the acceptance of the authors' public code (FlexibleFilament), not of the paper's text",
        *[f"% {c['class']}: {c['paper']} of the paper's entries, {c['new']} new" for c in counts],
        r"\begin{tabular}{ccccll}",
        r"\hline",
        r"$\bar\mu$ & $\sigma$ & $p$ & paper & class & evidence \\",
        r"\hline",
    ]
    for row in rows:
        mant, expo = f"{row['mubar']:.2e}".split("e")
        star = "*" if row["paper_star"] else ""
        listed = ("yes" + star) if row["in_paper"] else "no"
        evidence = row["evidence"].replace("_", r"\_")
        lines.append(
            f"${mant}\\times10^{{{int(expo)}}}$ & {row['sigma']:g} & {row['period']} & "
            f"{listed} & {row['class']} & {evidence}" + r" \\"
        )
    lines += [r"\hline", r"\end{tabular}", ""]
    _atomic_text(tex_path, "\n".join(lines))
    return rows
