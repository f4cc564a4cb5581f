"""The mixing summary: the study's headline numbers beside the paper's claims (CSV, Markdown).

One row per quantity, in a long layout: ``quantity`` (a key such as
``msd_slope`` or ``tail_x_power_law_exponent``), ``value``, ``low`` and
``high`` (its interval, empty if none), ``unit``, ``paper`` (the paper's
claim where it makes one), ``verdict`` (only what the interval says about
that claim: inside or outside; nothing tuned), ``description`` and
``notes``. The rows: the run (point, periods, tracers), the filament's
state over the window (``window_state``: steady or transient), the MSD
slope over the last decade of q (raw and about the mean drift; from the
cells and from the whole window; per time block) with whether the time
blocks agree, and every tail fit with its goodness of fit.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from .dataset import COMPONENTS, KINDS, PAPER_TAIL

COLUMNS = ("quantity", "value", "low", "high", "unit", "paper", "verdict", "description", "notes")
PAPER_SLOPE = 1.0  # MSD ~ q at large q
PAPER_ALPHA = 3.0  # in-plane CCDF ~ x^-3
SLOPE_CLAIM = "MSD ~ q (slope 1) at large q"


def _num(value) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        return float("nan")


def _inside(value: float, lo: float, hi: float) -> str:
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return "no interval"
    return "inside the interval" if lo <= value <= hi else "outside the interval"


def _row(
    quantity, description, value="", low="", high="", unit="1", paper="", verdict="", notes=""
) -> dict[str, Any]:
    return {
        "quantity": quantity,
        "value": value,
        "low": low,
        "high": high,
        "unit": unit,
        "paper": paper,
        "verdict": verdict,
        "description": description,
        "notes": notes,
    }


def _slope_rows(ds: xr.Dataset) -> list[dict[str, Any]]:
    rows = []
    for prefix, key, what in (
        ("msd.slope", "msd_slope", "MSD slope over the last decade of q, from the cells"),
        ("msd_centred.slope", "msd_slope_centred", "the same about the mean drift"),
        ("msd.window_slope", "msd_window_slope", "MSD slope over the window's last decade"),
        ("msd_centred.window_slope", "msd_window_slope_centred", "the same about the drift"),
    ):
        value = _num(ds.attrs.get(prefix))
        lo, hi = _num(ds.attrs.get(f"{prefix}_ci_low")), _num(ds.attrs.get(f"{prefix}_ci_high"))
        cells = str(ds.attrs.get(f"{prefix}_cells", ""))
        blocks, groups = (cells.split("x") + ["?", "?"])[:2]
        notes = (
            f"q = {ds.attrs.get(f'{prefix}_q_min', '?')}..{ds.attrs.get(f'{prefix}_q_max', '?')}; "
            f"{blocks} time block(s) x {groups} tracer groups"
        )
        if blocks == "1":
            notes += " (tracer groups only: the filament's history is not sampled)"
        verdict = f"1 is {_inside(PAPER_SLOPE, lo, hi)}"
        if math.isfinite(lo) and lo > PAPER_SLOPE:
            verdict += "; faster than diffusive"
        rows.append(_row(key, what, value, lo, hi, "1", SLOPE_CLAIM, verdict, notes))
        if key == "msd_slope":
            for end in ("q_min", "q_max"):
                rows.append(
                    _row(
                        f"msd_{end}",
                        f"the first and last q of that fit ({end})",
                        ds.attrs.get(f"{prefix}_{end}", ""),
                    )
                )
    if "block_msd_slope" in ds and ds.sizes.get("time_block", 0):
        rows.append(
            _per_block_row(
                ds,
                "msd_slope_blocks",
                "MSD slope per time block (groups only)",
                "block_msd_slope",
                1.0,
                SLOPE_CLAIM,
            )
        )
    p = _num(ds.attrs.get("msd.subwindow_p"))
    verdict = "agree" if p >= 0.05 else "differ beyond their errors" if p < 0.05 else ""
    notes = (
        f"chi2 = {_num(ds.attrs.get('msd.subwindow_chi2')):.3g} with "
        f"{ds.attrs.get('msd.subwindow_dof', '?')} dof"
    )
    rows.append(
        _row(
            "msd_blocks_agree_p",
            "chi2 p of the time blocks' MSD slopes agreeing",
            p,
            "",
            "",
            "1",
            "statistically stationary state",
            verdict,
            notes,
        )
    )
    return rows


def _per_block_row(ds, key, description, name, scale, paper, select=None) -> dict[str, Any]:
    """One row listing a quantity per time block: 'periods a-b: v [lo, hi]' in the notes."""
    sel = ds if select is None else ds.sel(**select)
    parts = []
    for b in range(ds.sizes["time_block"]):
        start, stop = int(ds["time_block_start"].values[b]), int(ds["time_block_stop"].values[b])
        base = "tail_block_parameter" if name == "tail" else name
        low = "tail_block_ci_low" if name == "tail" else f"{name}_ci_low"
        high = "tail_block_ci_high" if name == "tail" else f"{name}_ci_high"
        value = sel[base].values[b] * scale
        lo, hi = sel[low].values[b] * scale, sel[high].values[b] * scale
        text = "too few" if not np.isfinite(value) else f"{value:.3g} [{lo:.3g}, {hi:.3g}]"
        if name == "tail":
            text += f" (n = {int(np.nan_to_num(sel['tail_block_n'].values[b]))})"
        parts.append(f"periods {start}-{stop}: {text}")
    return _row(key, description, paper=paper, notes="; ".join(parts))


def _tail_rows(ds: xr.Dataset) -> list[dict[str, Any]]:
    rows = []
    length = _num(ds.attrs["filament.length"])
    for c in COMPONENTS:
        for kind in KINDS:
            key = f"tail.{c}.{kind}"
            value = _num(ds.attrs.get(f"{key}.parameter"))
            if not math.isfinite(value):
                continue
            lo, hi = _num(ds.attrs.get(f"{key}.ci_low")), _num(ds.attrs.get(f"{key}.ci_high"))
            where = "out of plane" if c == "z" else "in plane"
            lr_z = _num(ds.attrs.get(f"{key}.lr_z"))
            lr_p = _num(ds.attrs.get(f"{key}.lr_p"))
            favoured = "neither"
            if lr_p < 0.05:
                favoured = "power law" if lr_z > 0 else "exponential"
            notes = (
                f"x_min = {_num(ds.attrs.get(f'{key}.x_min')) / length:.3g} L, "
                f"{ds.attrs.get(f'{key}.n_tail')} of {ds.sizes['cycle'] * ds.sizes['tracer']} "
                f"samples; KS D = {_num(ds.attrs.get(f'{key}.ks')):.3g}; Vuong z = {lr_z:.3g} "
                f"({favoured} favoured at 5 %, p = {lr_p:.2g}); "
                f"time blocks agree p = {_num(ds.attrs.get(f'{key}.subwindow_p')):.2g}"
            )
            if kind == "power_law":
                name = f"tail_{c}_power_law_exponent"
                description = f"{where} |d{c}|: power-law exponent alpha of the CCDF"
                paper = "alpha = 3 (CPDF ~ x^-3)" if c != "z" else "exponential tail"
                verdict = f"3 is {_inside(PAPER_ALPHA, lo, hi)}" if c != "z" else ""
            else:
                name = f"tail_{c}_exponential_rate_L"
                description = f"{where} |d{c}|: exponential rate lambda of the CCDF, times L"
                value, lo, hi = value * length, lo * length, hi * length
                paper = "exponential tail" if c == "z" else "power-law tail"
                verdict = ""
            law = "power law" if kind == "power_law" else "exponential"
            if PAPER_TAIL[c] == kind:
                claimed = law
                agree = favoured == claimed
                said = f"{claimed} {'favoured' if agree else 'not favoured'} over the other"
                verdict = "; ".join(v for v in (verdict, said) if v)
            rows.append(_row(name, description, value, lo, hi, "1", paper, verdict, notes))
            gof = _num(ds.attrs.get(f"{key}.gof_p"))
            if math.isfinite(gof):
                rows.append(
                    _row(
                        f"tail_{c}_{kind}_p",
                        f"bootstrap goodness of fit of that {law} tail",
                        gof,
                        paper=paper,
                        verdict="rejected at 5 %" if gof < 0.05 else "not rejected at 5 %",
                        notes=f"{ds.attrs.get(f'{key}.gof_samples')} samples; "
                        "independent samples assumed, which the displacements are not",
                    )
                )
            if PAPER_TAIL[c] == kind and ds.sizes.get("time_block", 0):
                rows.append(
                    _per_block_row(
                        ds,
                        f"{name}_blocks",
                        f"{description}, per time block at the same x_min (groups only)",
                        "tail",
                        1.0 if kind == "power_law" else length,
                        paper,
                        {"xyz": c, "kind": kind},
                    )
                )
    return rows


def _state_notes(ds, lam, chaotic, n_blocks) -> str:
    if not (lam.size and np.any(np.isfinite(lam))):
        return "no Lyapunov estimate"
    return (
        f"{chaotic} of {n_blocks} blocks of {ds.attrs.get('window.block_periods')} periods "
        f"chaotic; block Lyapunov exponents {np.nanmin(lam):.3g} to {np.nanmax(lam):.3g} "
        "per period"
    )


def summary_rows(ds: xr.Dataset) -> list[dict[str, Any]]:
    """The summary's rows (:data:`COLUMNS`) from a mixing study Dataset."""
    n_periods = ds.sizes["strobe"] - 1
    lam = ds["state_block_lyapunov"].values if "state_block_lyapunov" in ds else np.empty(0)
    labels = [str(v) for v in ds["state_block_label"].values] if lam.size else []
    chaotic = sum(lab == "chaotic" for lab in labels)
    verdict = str(ds.attrs.get("window.verdict", ""))
    # steady or transient, for a reader and for a program; the label says which steady state
    state = "steady" if verdict == "steady chaotic" else verdict.split(" ")[0] if verdict else ""
    a = ds.attrs
    rows = [
        _row(
            "point",
            "the study's point",
            "",
            unit="",
            notes=f"sigma = {_num(a['flow.sigma']):g}, mubar = {_num(a['derived.mubar']):.4g}, "
            f"N = {int(a['filament.n_beads'])}, L = {_num(a['filament.length']):g}",
        ),
        _row(
            "periods",
            "periods of tracer advection",
            n_periods,
            paper=">= 128 (t = 128T shown)",
            notes=f"after a spin-up of {a.get('tracers.spin_up_periods', '?')} periods",
        ),
        _row(
            "tracers",
            "tracers",
            ds.sizes["tracer"],
            notes=f"{a.get('tracers.n_rings')} rings x {a.get('tracers.per_ring')}",
        ),
        _row(
            "window_state",
            "the filament's state over the window (steady: every block chaotic)",
            state or "not judged",
            unit="",
            paper="statistically stationary (complex phase)",
            verdict=verdict,
            notes=_state_notes(ds, lam, chaotic, len(labels)),
        ),
    ]
    rows += _slope_rows(ds)
    rows += _tail_rows(ds)
    return rows


def _fmt(value, digits: int = 4) -> str:
    if isinstance(value, float | np.floating):
        return "" if np.isnan(value) else f"{float(value):.{digits}g}"
    return str(value)


def write_summary(
    ds: xr.Dataset, csv_path: str | Path, md_path: str | Path, source: str = ""
) -> tuple[Path, Path]:
    """Write :func:`summary_rows` as CSV and as a Markdown table with its provenance."""
    from ..io import publish_file

    rows = summary_rows(ds)
    csv_path, md_path = Path(csv_path), Path(md_path)
    for path in (csv_path, md_path):
        path.parent.mkdir(parents=True, exist_ok=True)
    tmp = csv_path.with_name(f".{csv_path.name}.tmp")
    with open(tmp, "w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(COLUMNS)
        for row in rows:
            writer.writerow([_fmt(row[key], 6) for key in COLUMNS])
    publish_file(tmp, csv_path)
    lines = [
        "# Mixing summary (paper III.C, fig. 5)",
        "",
        f"From `{source or 'the mixing study'}`, filsim {ds.attrs.get('filsim_version', '?')} "
        f"(git {ds.attrs.get('git_revision', '?')}; the run: git "
        f"{ds.attrs.get('run.git_revision', ds.attrs.get('git_revision', '?'))}). Intervals at "
        f"{_num(ds.attrs.get('msd.slope_confidence', 0.95)):.0%} from independent cells "
        "(time blocks x interleaved tracer groups); the verdict says where the paper's value "
        "lies, nothing more.",
        "",
        "| quantity | value | interval | paper | verdict | notes |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for row in rows:
        interval = ""
        if _fmt(row["low"]) or _fmt(row["high"]):
            interval = f"[{_fmt(row['low'])}, {_fmt(row['high'])}]"
        cells = [
            f"{row['description']} (`{row['quantity']}`)",
            _fmt(row["value"]),
            interval,
            row["paper"],
            row["verdict"],
            row["notes"],
        ]
        lines.append("| " + " | ".join(str(c).replace("|", "\\|") for c in cells) + " |")
    tmp = md_path.with_name(f".{md_path.name}.tmp")
    tmp.write_text("\n".join(lines) + "\n")
    publish_file(tmp, md_path)
    return csv_path, md_path
