"""Table II entry by entry (filsim.report.table2_entries.classify_table2) on a synthetic table.

Cycle files made from the logistic map x -> r x (1 - x) at r = 3.83 (the fixed point
1 - 1/r, the 3-cycles, a period-2 solve that lands on the fixed point, failed
solves) and from hand-made filament orbits (N = 4 beads: straight and buckled
period-1 shapes), placed at cells of the paper's table, one case per class.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from numpy.polynomial import Polynomial

from filsim.io import write_dataset
from filsim.orbits.maps import IteratedMap
from filsim.orbits.search import cycles_dataset
from filsim.orbits.shooting import CycleResult, periodic_orbit
from filsim.orbits.straight import StraightPoint, straight_dataset
from filsim.report.table2_entries import (
    CONFIRMED,
    NEAR_RETURN,
    NO_NEAR_RETURN,
    NOT_SEARCHED,
    SHORTER,
    classify_table2,
    entry_class_counts,
    write_table2_entries,
)

R = 3.83


def logistic() -> IteratedMap:
    return IteratedMap(lambda x: R * x * (1.0 - x), lambda x, v: R * (1.0 - 2.0 * x) * v)


def three_cycle_point() -> float:
    f = Polynomial([0.0, R, -R])
    roots = (f(f(f)) - Polynomial([0.0, 1.0])).roots()
    real = np.sort(roots[np.abs(roots.imag) < 1e-9].real)
    return float(real[np.min(np.abs(real[:, None] - [0.0, 1 - 1 / R]), axis=1) > 1e-6][0])


def filament_orbit(angles, floquet) -> CycleResult:
    """A period-1 orbit of 4 beads: turning angles, unit bond lengths, psi 0.3."""
    z = np.concatenate([angles, np.ones(3), [0.3]])
    return CycleResult(z, 1, 1e-11, 3, np.asarray(floquet, np.complex128), True, "ok",
                       solved_period=1, orbit=z[None])  # fmt: skip


def write(tmp_path, name, results, mubar, sigma, p_max, returns=None, **attrs):
    attrs = {"derived.mubar": mubar, "flow.sigma": sigma, "cycles.param.p_max": p_max, **attrs}
    ds = cycles_dataset(results, attrs)
    if returns is not None:
        ds = ds.assign(closest_return=("return_period", returns)).assign_coords(
            return_period=np.arange(1, len(returns) + 1)
        )
    return write_dataset(ds, tmp_path / f"{name}.nc")


@pytest.fixture
def files(tmp_path):
    fmap = logistic()
    fixed = periodic_orbit(fmap, np.array([0.7]), 1, tol=1e-13)
    three = periodic_orbit(fmap, np.array([three_cycle_point()]), 3, tol=1e-13)
    onto_fixed = periodic_orbit(fmap, np.array([1 - 1 / R + 1e-3]), 2, tol=1e-13)
    failed4 = periodic_orbit(fmap, np.array([0.3]), 4, tol=1e-13, max_iter=1)
    assert fixed.success and three.success and three.period == 3
    assert onto_fixed.success and onto_fixed.period == 1 and onto_fixed.solved_period == 2
    assert not failed4.success
    # (1.67e6, 1): the paper lists 1 2 3 4 5 7 9 22 44; searched up to 5
    # the search's multipliers at the failed period-4 iterate (near_miss_floquet)
    near4 = dataclasses.replace(failed4, floquet=np.array([1.004, 0.25], np.complex128))
    a = write(tmp_path, "a", [fixed, three, onto_fixed, near4], 1.67e6, 1.0, 5,
              returns=[0.4, 0.3, 0.0, 1.2e-2, 0.3])  # fmt: skip
    # (3.35e4, 1): the paper lists 1; a 3-cycle it does not list, and a period-1
    # solve that met only 1e-7 (no closest returns recorded)
    loose = dataclasses.replace(fixed, residual_norm=1e-7)
    b = write(tmp_path, "b", [three, loose], 3.35e4, 1.0, 3)
    # the filament's period 1: straight (with the family's multiplier 1), buckled
    rest = {"derived.rest_length": 0.5}
    c = write(tmp_path, "c", [filament_orbit([0.0, 0.0], [1.0, 0.4])], 3.35e4, 0.75, 3, **rest)
    d = write(tmp_path, "d", [filament_orbit([0.3, -0.2], [1.2, 0.5])], 4.47e4, 0.75, 3, **rest)
    # (4.47e4, 1): its seeds restricted to period 2
    e = write(tmp_path, "e", [failed4], 4.47e4, 1.0, 3, **{"cycles.param.periods": "2"})
    return [a, b, c, d, e]


def by_key(rows):
    return {(r["mubar"], r["sigma"], r["period"]): r for r in rows}


def test_every_entry_gets_one_class_with_its_evidence(files):
    rows = by_key(classify_table2(files, p_max=3))
    cell = {p: rows[(1.67e6, 1.0, p)] for p in (1, 2, 3, 4, 5, 7, 9, 22, 44)}
    assert cell[1]["class"] == CONFIRMED and cell[1]["shape"] == ""  # not a filament
    assert float(cell[1]["multipliers"]) == pytest.approx(2.0 - R, abs=1e-10)
    assert cell[1]["stable"] == "no"  # |2 - r| = 1.83
    assert cell[3]["class"] == CONFIRMED and cell[3]["residual"] <= 1e-9
    assert cell[3]["stable"] == "yes"  # the first 3-cycle root is the stable one at 3.83
    assert cell[2]["class"] == SHORTER and cell[2]["converged_to"] == "1"
    assert cell[4]["class"] == NEAR_RETURN
    assert cell[4]["closest_return"] == pytest.approx(1.2e-2)
    assert cell[4]["best_failed_residual"] > 1e-9 and cell[4]["attempts"] == 1
    assert cell[4]["multipliers"] == "1.004 0.25"
    assert "multipliers there 1.004 0.25" in cell[4]["evidence"]
    assert cell[5]["class"] == NO_NEAR_RETURN and "no seed solved" in cell[5]["evidence"]
    for p in (7, 9, 22, 44):
        assert cell[p]["class"] == NOT_SEARCHED and "p_max 5" in cell[p]["evidence"]
    assert all(r["in_paper"] == 1 for r in cell.values())
    # a period the paper does not list, and a loose solve standing for a near return
    new = rows[(3.35e4, 1.0, 3)]
    assert new["class"] == CONFIRMED and new["in_paper"] == 0
    loose = rows[(3.35e4, 1.0, 1)]
    assert loose["class"] == NEAR_RETURN and loose["best_failed_residual"] == 1e-7
    assert "no closest return recorded" in loose["evidence"]
    # the straight fixed point (stable apart from the family's 1) and a buckled one
    straight, buckled = rows[(3.35e4, 0.75, 1)], rows[(4.47e4, 0.75, 1)]
    assert (straight["shape"], straight["stable"]) == ("straight", "yes")
    assert (buckled["shape"], buckled["stable"]) == ("buckled", "no")
    assert rows[(4.47e4, 1.0, 1)]["class"] == NOT_SEARCHED
    assert rows[(4.47e4, 1.0, 1)]["evidence"] == "not in periods"
    assert len(rows) == 9 + 2 + 1 + 1 + 1


def test_class_counts_and_the_written_tables(files, tmp_path):
    out = [tmp_path / n for n in ("entries.csv", "entries.tex", "classes.csv")]
    rows = write_table2_entries(files, *out, p_max=3)
    counts = {c["class"]: (c["paper"], c["new"]) for c in entry_class_counts(rows)}
    assert counts == {
        CONFIRMED: (2, 1),
        f"{CONFIRMED}, straight fixed point": (1, 0),
        f"{CONFIRMED}, buckled": (1, 0),
        SHORTER: (1, 0),
        NEAR_RETURN: (2, 0),
        NO_NEAR_RETURN: (1, 0),
        NOT_SEARCHED: (5, 0),
    }
    assert sum(p for p, _ in counts.values()) == sum(r["in_paper"] for r in rows)
    lines = out[0].read_text().splitlines()
    assert lines[0].startswith("mubar,sigma,period,in_paper,paper_star,class,")
    assert len(lines) == 1 + len(rows)
    tex = out[1].read_text()
    assert "FlexibleFilament" in tex and tex.count(r"\\") == 1 + len(rows)
    assert out[2].read_text().splitlines()[0] == "class,paper,new"


def straight_file(tmp_path, name, mubar, sigma, leading, held=True):
    """A cell's straight fixed point at orientations k pi / len(leading): multipliers
    (family's 1, then ``leading``), held or not at every orientation."""
    points = []
    for k, lead in enumerate(leading):
        psi = k * np.pi / len(leading)
        mult = np.array([1.0 + 1e-9, lead, 0.1 * lead], np.complex128)
        order = np.argsort(-np.abs(mult), kind="stable")
        points.append(
            StraightPoint(
                psi=psi,
                state=np.concatenate([np.zeros(2), np.ones(3), [psi]]),
                residual=1e-12 if held else 1e-3,
                multipliers=mult[order],
                family=int(np.flatnonzero(order == 0)[0]),
                leading=float(lead),
                held=held,
            )
        )
    ds = straight_dataset(points, 4, {"derived.mubar": mubar, "flow.sigma": sigma})
    return write_dataset(ds, tmp_path / f"straight_{name}.nc")


@pytest.fixture
def straight_files(tmp_path):
    return [
        straight_file(tmp_path, "a", 1.67e6, 1.0, [0.9, 3.0, 5.0, 2.0]),
        straight_file(tmp_path, "b", 3.35e4, 1.0, [0.5, 0.8, 1.5, 0.7]),
        straight_file(tmp_path, "c", 3.35e4, 0.75, [0.5, 0.6, 0.7, 0.6]),
        straight_file(tmp_path, "d", 4.47e4, 0.75, [0.5, 2.0, 2.0, 2.0]),
        # the straight chain not held over a period anywhere: no match
        straight_file(tmp_path, "e", 4.47e4, 1.0, [0.5, 2.0, 2.0, 2.0], held=False),
    ]


def test_the_straight_fixed_point_confirms_period_one_apart_from_buckled_orbits(
    files, straight_files, tmp_path
):
    rows = by_key(classify_table2(files, 3, straight_files))
    # no period-1 orbit of residual 1e-9 from the search; the straight chain is one
    loose = rows[(3.35e4, 1.0, 1)]
    assert (loose["class"], loose["shape"], loose["stable"]) == (CONFIRMED, "straight", "yes")
    assert loose["residual"] == 1e-12
    assert (
        loose["straight"]
        == "stable at 3 of 4 orientations (leading 0.5 to 0.8); unstable at 1 (leading up to 1.5)"
    )
    # the flow-aligned chain's multipliers, without the family's
    assert loose["multipliers"] == "0.5 0.05"
    assert "search: no closest return recorded" in loose["evidence"]
    # a buckled orbit confirmed by the search stays the match; the straight is stated
    buckled = rows[(4.47e4, 0.75, 1)]
    assert (buckled["class"], buckled["shape"]) == (CONFIRMED, "buckled")
    assert buckled["straight"].startswith("stable at 1 of 4") and "up to 2" in buckled["straight"]
    # not held anywhere: the search's class stands
    assert rows[(4.47e4, 1.0, 1)]["class"] == NOT_SEARCHED
    assert rows[(4.47e4, 1.0, 1)]["straight"] == "not held at 4"
    # only period 1 gets the straight fixed point
    assert (
        rows[(1.67e6, 1.0, 4)]["straight"] == "" and rows[(1.67e6, 1.0, 4)]["class"] == NEAR_RETURN
    )
    out = [tmp_path / n for n in ("entries.csv", "entries.tex", "classes.csv")]
    counts = {
        c["class"]: (c["paper"], c["new"])
        for c in entry_class_counts(write_table2_entries(files, *out, 3, straight_files))
    }
    assert counts[f"{CONFIRMED}, straight fixed point"] == (2, 0)
    assert counts[f"{CONFIRMED}, buckled"] == (1, 0)
    assert counts[NEAR_RETURN] == (1, 0)  # the loose period-1 solve is now confirmed
    assert "straight" in out[0].read_text().splitlines()[0].split(",")


def test_a_cell_without_its_straight_file_is_an_error(files, straight_files):
    with pytest.raises(
        ValueError, match="no straight fixed point file for mubar 44700, sigma 0.75"
    ):
        classify_table2(files, 3, straight_files[:3])


def test_straight_summary_tells_an_arc_of_stable_orientations_from_the_aligned_chain():
    from filsim.orbits.straight import ALIGNED_ONLY, straight_summary

    def summary(leading, held=True):
        ds = straight_dataset(
            [
                StraightPoint(
                    k * np.pi / len(leading),
                    np.zeros(6),
                    1e-12 if held else 1.0,
                    np.array([1.0, lead], np.complex128),
                    0,
                    lead,
                    held,
                )
                for k, lead in enumerate(leading)
            ],  # fmt: skip
            4,
        )
        return straight_summary(ds)

    assert summary([0.9, 0.95, 2.0, 3.0])["stable"] == "yes"
    assert summary([0.9, 2.0, 2.0, 3.0])["stable"] == ALIGNED_ONLY
    assert summary([1.5, 0.9, 2.0, 3.0])["stable"] == "yes"  # stable, not aligned
    assert summary([1.5, 2.0, 2.0, 3.0])["stable"] == "no"
    gone = summary([0.9, 2.0, 2.0, 3.0], held=False)
    assert (gone["stable"], gone["held"], gone["straight"]) == ("no", False, "not held at 4")
