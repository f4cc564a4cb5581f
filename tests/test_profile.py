"""The step profile (filsim.studies.profile): its counts are the period's, its parts add up."""

from __future__ import annotations

import numpy as np
import pytest

from filsim.integrate import N_COUNTERS, get_method
from filsim.report.tables import write_profile_table
from filsim.scene import Scene
from filsim.studies.bench import buckled_state
from filsim.studies.profile import COMPONENTS, step_profile

SCENE = {"filament.n_beads": 16, "filament.mubar": 3.35e5}


def test_counts_are_those_of_the_period_and_the_parts_add_up(tmp_path):
    scene = Scene().replace(SCENE)
    ds = step_profile(scene, 1e-5, warm_periods=1, repeats=1, loops=50)
    # the same period, integrated again: the kernels are deterministic
    y = np.ascontiguousarray(buckled_state(scene, 1), dtype=float).ravel()
    method = get_method("ndf")
    counters = np.zeros(N_COUNTERS, dtype=np.int64)
    fparams, iparams = scene.packed()
    method.advance(y, 0.0, scene.derived().period, 0.0, 1e-5, 1e-5, fparams, iparams,
                   10**7, counters, method.new_history(y.size))  # fmt: skip
    assert int(ds["period_n_steps"]) == counters[0]
    assert int(ds["period_n_rejected"]) == counters[1]
    for component, counter in COMPONENTS.items():
        calls = float(ds["calls_per_period"].sel(component=component))
        if counter is None:
            assert np.isnan(calls)
        else:
            assert calls == {"n_rhs": counters[2], "n_jac": counters[3], "n_lu": counters[4],
                             "n_solve": counters[5]}[counter]  # fmt: skip
    # block_lu is a difference of two timings (with and without the matrix's copy)
    alone = ds["time_per_call"].drop_sel(component="block_lu").values
    assert np.all(alone > 0) and np.isfinite(float(ds["time_per_call"].sel(component="block_lu")))
    kernels = np.nansum(ds["time_per_period"].values)
    assert float(ds["step_control_per_period"]) == pytest.approx(
        float(ds["cpu_time_per_period"]) - kernels, rel=1e-12, abs=1e-12
    )
    path = tmp_path / "profile.nc"
    ds.to_netcdf(path)
    rows = write_profile_table(path, tmp_path / "p.csv", tmp_path / "p.md")
    assert [r["kernel"] for r in rows] == [*COMPONENTS, "step_control", "period"]
    assert (
        "| Newton matrix diag*I - J assembled and block-factored in one pass |"
        in (tmp_path / "p.md").read_text()
    )


def test_non_local_drag_is_refused():
    scene = Scene().replace({**SCENE, "fluid.drag": "rotne_prager"})
    with pytest.raises(ValueError, match="local drag"):
        step_profile(scene, 1e-5, warm_periods=0, repeats=1, loops=1)
