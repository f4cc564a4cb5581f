"""The orbit figures: table II entry by entry, fig. 2B from the classified entries, fig. 3A-B.

The entries come from the synthetic table of ``test_table2_entries`` (the logistic
map at r = 3.83 and hand-made 4-bead filament orbits); the orbit is a hand-made
period-3 filament orbit of 8 beads.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest
from matplotlib.colors import to_rgba
from test_table2_entries import files  # noqa: F401  (fixture)

from filsim import shape
from filsim.orbits.search import cycles_dataset
from filsim.orbits.shooting import CycleResult
from filsim.report.figures import (
    ENTRY_CLASS_COLOURS,
    ENTRY_CLASS_LABELS,
    leading_period_figure,
    orbit_figure,
    table2_classes_figure,
)
from filsim.report.table2_entries import entry_class_counts, write_table2_entries
from filsim.report.tables import PAPER_TABLE2


@pytest.fixture
def entries(files, tmp_path):  # noqa: F811
    out = [tmp_path / n for n in ("entries.csv", "entries.tex", "classes.csv")]
    rows = write_table2_entries(files, *out, p_max=3)
    return out[0], rows


def _style_class(row):
    name = row["class"]
    if name == "confirmed" and row["period"] == 1 and row["shape"]:
        name += ", buckled" if "buckled" in row["shape"] else ", straight fixed point"
    return name


def test_classes_figure_draws_every_entry_in_its_class_colour(entries):
    path, rows = entries
    fig = table2_classes_figure(str(path))
    axes = [ax for ax in fig.axes if ax.collections]
    assert [ax.get_title() for ax in axes] == [r"$\sigma$ = 0.75", r"$\sigma$ = 1"]
    drawn = []
    for ax, sigma in zip(axes, (0.75, 1.0), strict=True):
        for coll in ax.collections:
            (x, y) = coll.get_offsets()[0]
            filled = coll.get_facecolor().size and coll.get_facecolor()[0][3] > 0
            colour = coll.get_facecolor()[0] if filled else coll.get_edgecolor()[0]
            drawn.append((sigma, int(x), bool(filled), tuple(np.round(colour, 6))))
    expected = [
        (r["sigma"], r["period"], bool(r["in_paper"]),
         tuple(np.round(to_rgba(ENTRY_CLASS_COLOURS[_style_class(r)]), 6)))
        for r in rows
    ]  # fmt: skip
    assert sorted(drawn) == sorted(expected)
    # the legend counts each class as entry_class_counts does
    legend = [t.get_text() for t in fig.axes[-1].get_legend().get_texts()]
    for count in entry_class_counts(rows):
        if count["paper"] or count["new"]:
            label = ENTRY_CLASS_LABELS.get(count["class"], count["class"])
            assert f"{label} ({count['paper']} paper, {count['new']} new)" in legend
    assert any("FlexibleFilament" in t.get_text() for t in fig.texts)


def test_leading_period_as_the_paper_lists_it_and_as_confirmed(entries):
    """Confirmed here: (1.67e6, 1) leads with 3 as the paper does; (3.35e4, 1) with a
    new 3 (the paper: 1); (3.35e4, 0.75) with the straight fixed point only, (4.47e4,
    0.75) with a buckled period 1 (the paper: 1 at both); (4.47e4, 1) nothing."""
    path, _ = entries
    fig = leading_period_figure(str(path))
    paper_ax, ours_ax = fig.axes[:2]
    assert len(paper_ax.collections) == len(PAPER_TABLE2) == 48
    assert sorted(t.get_text() for t in ours_ax.texts) == ["1", "1s", "3", "3"]
    # four leading periods, three of them the paper's (ringed), one cross
    assert len(ours_ax.collections) == 4 + 3 + 1
    assert "the same leading period at 3" in ours_ax.get_title()


def _period3_orbit(n=8, length=1.28):
    s = np.linspace(0.0, 1.0, n - 2)
    orbit = np.array(
        [
            np.concatenate([0.3 * np.sin((2 + k) * np.pi * s), np.ones(n - 1), [1.4 + 0.1 * k]])
            for k in range(3)
        ]
    )
    res = CycleResult(orbit[0], 3, 1e-11, 3, np.array([0.9 + 0j]), True, "ok", solved_period=3,
                      orbit=orbit)  # fmt: skip
    rest = length / (n - 1)
    attrs = {"derived.mubar": 1.67e6, "flow.sigma": 1.0, "filament.length": length,
             "derived.rest_length": rest}  # fmt: skip
    return cycles_dataset([res], attrs, rest_length=rest), orbit, rest


def test_orbit_figure_real_space_colours_and_theta():
    ds, orbit, rest = _period3_orbit()
    length = 1.28
    fig = orbit_figure(ds)
    ax_r, ax_k = fig.axes[:2]
    assert (ax_r.get_xlabel(), ax_r.get_ylabel()) == ("x / L", "y / L")
    assert ax_k.get_xlabel() == "s / L"
    lines = {ln.get_label(): ln for ln in ax_r.get_lines() if ln.get_label().startswith("t = ")}
    # the paper's blue, orange and green for t = 0, T, 2T; the return dashed on top of 0
    for label, colour in (("t = 0", "C0"), ("t = 1T", "C1"), ("t = 2T", "C2")):
        assert to_rgba(lines[label].get_color()) == to_rgba(colour)
    back = lines["t = 3T (on top of t = 0)"]
    assert back.get_linestyle() == "--"
    assert np.allclose(back.get_xydata(), lines["t = 0"].get_xydata())
    # real space in units of L: the drawn end-to-end distance is the shape's over L
    z = orbit[0]
    pos = shape.positions_from_curvature(z[:6] / rest, rest, np.zeros(2), z[-1], z[6:13] * rest)
    drawn = lines["t = 0"].get_xydata()
    assert np.linalg.norm(drawn[-1] - drawn[0]) == pytest.approx(
        shape.end_to_end(pos) / length, rel=1e-12
    )
    # Theta drawn is the shape's Theta
    theta = shape.theta(pos)
    assert any(t.get_text() == rf"$\Theta$ = {theta:.3f}" for t in ax_r.texts)
    assert any("end-to-end" in t.get_text() for t in ax_r.texts)
    assert any("tangent at" in t.get_text() for t in ax_r.texts)
