"""The straight filament as a family of fixed points of the period map
(filsim.orbits.straight): a fixed point at every orientation, the family's multiplier 1,
and the analytic limit of the flow-aligned chain, which no strain reaches."""

from __future__ import annotations

import numpy as np
import pytest
from cf_checks import assert_cf_attributes

from filsim.orbits.maps import ShapeMap
from filsim.orbits.straight import (
    HELD_RESIDUAL,
    straight_fixed_point,
    straight_multipliers,
    straight_state,
)
from filsim.scene import Scene

N = 8
RTOL = 1e-10


def _map(mubar=3.35e5, steps=1):
    scene = Scene.from_dict(
        {
            "filament": {"n_beads": N, "bead_diameter": 0.005, "mubar": mubar},
            "flow": {"kind": "periodic_shear", "shear_rate": 2.0, "sigma": 1.0},
            "integrator": {"method": "rodas4", "rtol": RTOL, "atol": RTOL},
        }
    )
    return ShapeMap(scene, steps_per_period=steps)


def test_aligned_chain_is_a_fixed_point_at_rest_length():
    # along the flow the rate of strain along the chain vanishes: nothing moves
    fmap = _map()
    z = straight_state(fmap, 0.0)
    assert np.linalg.norm(fmap.step(z, 1) - z) <= 1e-14 * np.linalg.norm(z)
    zf, iterations = straight_fixed_point(fmap, 0.0)
    np.testing.assert_allclose(zf, z, rtol=0, atol=1e-14)
    assert iterations == 1


@pytest.mark.parametrize("psi", [np.pi / 4, np.pi / 2, 3 * np.pi / 4])
def test_oblique_chain_is_a_fixed_point_with_stretched_bonds(psi):
    fmap = _map()
    z0 = straight_state(fmap, psi)
    # at rest length it is not one: the springs stretch and relax over the period
    assert np.linalg.norm(fmap.step(z0, 1) - z0) > 100 * RTOL * np.linalg.norm(z0)
    z, _ = straight_fixed_point(fmap, psi)
    n = fmap.n_beads
    np.testing.assert_array_equal(z[: n - 2], 0.0)
    assert z[-1] == psi
    assert not np.allclose(z[n - 2 : 2 * n - 3], 1.0, rtol=0, atol=1e-9)
    # held to the map's integration error, far below the rest-length state's miss
    assert np.linalg.norm(fmap.step(z, 1) - z) <= 1e3 * RTOL * np.linalg.norm(z)


def test_family_multiplier_is_one_at_every_orientation():
    points = straight_multipliers(_map(), [0.0, 0.7, np.pi / 2, 2.5])
    for p in points:
        assert p.held and p.residual <= HELD_RESIDUAL
        # the tangent of a curve of fixed points has multiplier 1, to the map's error
        assert abs(p.multipliers[p.family] - 1.0) <= 1e-6
        assert p.leading < abs(p.multipliers[p.family])


def test_aligned_chain_is_stable_and_stiffer_chains_more_so():
    # no strain along the aligned chain: only elastic relaxation, which a stiffer
    # filament (smaller mubar) does faster
    leading = [straight_multipliers(_map(mubar), [0.0])[0] for mubar in (3.35e4, 3.35e5, 3.35e6)]
    assert all(p.stable for p in leading)
    assert leading[0].leading < leading[1].leading < leading[2].leading < 1.0


def test_bad_input():
    with pytest.raises(ValueError, match="steps_per_period"):
        straight_multipliers(_map(steps=2), [0.0])
    with pytest.raises(ValueError, match="finite"):
        straight_multipliers(_map(), [np.nan])
    with pytest.raises(ValueError, match="finite"):
        straight_multipliers(_map(), [])
    with pytest.raises(ValueError, match="n_eig"):
        straight_multipliers(_map(), [0.0], n_eig=1)


def test_cell_file_from_a_run(tmp_path):
    # the workflow's `straight` rule on a short run of 8 beads: the file states every
    # orientation with its counters, and its summary for table II agrees with them
    from filsim.io import read_dataset, run_to_dataset, write_dataset
    from filsim.orbits.straight import straight_summary, straight_to_file
    from filsim.simulate import simulate

    scene = _map(mubar=3.35e4).scene.replace({"record.periods": 1})
    run = write_dataset(run_to_dataset(simulate(scene)), tmp_path / "run.nc")
    ds = straight_to_file(run, {"orientations": 4, "rtol": 1e-10}, tmp_path / "s.nc")
    back = read_dataset(tmp_path / "s.nc")
    np.testing.assert_allclose(back["psi"].values, np.arange(4) * np.pi / 4)
    assert back.attrs["straight.param.rtol"] == 1e-10
    assert back.attrs["integrator.method"] == "ndf"
    assert back.attrs["straight.n_orientations"] == 4
    n = int(back.attrs["straight.n_stable"] + back.attrs["straight.n_unstable"])
    assert n + back.attrs["straight.n_not_held"] == 4
    assert back["held"].values.all()
    assert_cf_attributes(back)
    family = back["family_multiplier_real"].values + 1j * back["family_multiplier_imag"].values
    assert np.all(np.abs(family - 1.0) <= 1e-6)
    # flow-aligned: no strain on the chain, so its bonds stay at rest length
    assert back["bond_stretch_max"].values[0] <= 1e-12 < back["bond_stretch_max"].values[1]
    assert back["stable"].values[0] == 1
    summary = straight_summary(back)
    assert summary["stable"] == "yes" and summary["held"]
    assert summary["straight"].startswith(f"stable at {back.attrs['straight.n_stable']} of 4")
    assert summary["multipliers"].size == back.sizes["multiplier"] - 1
    assert np.max(np.abs(summary["multipliers"])) == pytest.approx(float(ds["leading"][0]))
    with pytest.raises(ValueError, match="unknown straight settings"):
        straight_to_file(run, {"orientation": 4}, tmp_path / "x.nc")
    with pytest.raises(ValueError, match="orientations"):
        straight_to_file(run, {"orientations": 0}, tmp_path / "x.nc")
