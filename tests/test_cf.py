"""CF and ACDD conventions of every kind of filsim file, checked by the IOOS compliance
checker (UDUNITS parses every unit) and by :func:`cf_checks.assert_cf_attributes`.

The run file is checked in test_io.py, the workflow's outputs in test_workflow.py.
"""

from __future__ import annotations

import numpy as np
import pytest
from cf_checks import assert_cf_attributes, checker_messages

from filsim.dynamics.phases import classify, phase_dataset
from filsim.io import read_dataset, run_to_dataset, scene_attrs, write_dataset
from filsim.orbits.continuation import Continuation, continuation_dataset
from filsim.orbits.search import cycles_dataset
from filsim.orbits.shooting import CycleResult
from filsim.simulate import simulate
from filsim.studies.bench import stiffness_study

N = 16
SIZE = 2 * N - 2  # unknowns of the filament's map: N-2 angles, N-1 lengths, psi_0


def _written(ds, tmp_path, name):
    """Write, read back, check the attributes and run the checker; return its messages."""
    path = write_dataset(ds, tmp_path / name)
    assert_cf_attributes(read_dataset(path))
    return checker_messages(path)


def _no_errors(messages):
    assert messages["errors"] == [], messages["errors"]
    # dotted parameter names are the only warnings left (CF recommends letters,
    # digits and underscores in names)
    assert all("Naming Conventions" in m for m in messages["warnings"]), messages["warnings"]


@pytest.fixture(scope="module")
def scene():
    from filsim.scene import Scene

    return Scene.from_dict(
        {
            "filament": {"n_beads": N, "mubar": 3.0e4},
            "initial": {"perturbation": {"amplitude": 1e-2}},
            "integrator": {"rtol": 1e-6, "atol": 1e-6},
            "record": {"periods": 6},
        }
    )


def _orbit(rng, period, success=True):
    z = rng.normal(size=SIZE)
    orbit = np.vstack([z + 0.01 * k for k in range(period)]) if success else np.empty((0, SIZE))
    floquet = np.array([0.5 + 0.1j, 0.5 - 0.1j, 0.2]) if success else np.empty(0, complex)
    return CycleResult(
        z_star=z,
        period=period,
        residual_norm=1e-10 if success else 0.3,
        n_iter=4,
        floquet=floquet,
        success=success,
        message="converged" if success else "stalled",
        seed_index=7,
        solved_period=period,
        orbit=orbit,
        wall_time_s=0.5,
    )


pytest.importorskip("compliance_checker")


def test_phases_file(scene, tmp_path):
    result = classify(
        run_to_dataset(simulate(scene)), transient=2, tol=1e-2, max_period=2, straight_tol=1e-2
    )
    ds = phase_dataset(result, {"filament.mubar": 3.0e4, "flow.sigma": 1.0, "run_file": "r.nc"})
    _no_errors(_written(ds, tmp_path, "phase.nc"))


def test_cycles_file(scene, rng, tmp_path):
    results = [_orbit(rng, 1), _orbit(rng, 2), _orbit(rng, 3, success=False)]
    ds = cycles_dataset(results, scene_attrs(scene))
    assert "arc_length" in ds["curvature"].coords
    a = scene.derived().rest_length
    np.testing.assert_allclose(ds["arc_length"].values, np.arange(1, N - 1) * a)
    _no_errors(_written(ds, tmp_path, "cycles.nc"))


def test_cycles_file_without_a_converged_orbit_has_no_empty_attribute(scene, rng, tmp_path):
    ds = cycles_dataset([_orbit(rng, 2, success=False)], scene_attrs(scene))
    assert ds.attrs["cycles.periods"] == "none"
    _no_errors(_written(ds, tmp_path, "none.nc"))


@pytest.mark.parametrize("ends", [False, True])
def test_continuation_file(scene, rng, tmp_path, ends):
    orbits = [_orbit(rng, 1) for _ in range(3)]
    cont = Continuation(
        values=[3.0e4, 3.1e4, 3.2e4],
        results=orbits,
        end=3.25e4 if ends else None,
        failures=[(3.3e4, _orbit(rng, 1, success=False))],
        message="step below min_step" if ends else "reached the end",
    )
    ds = continuation_dataset(cont, "mubar", scene_attrs(scene))
    # the bracket is there only where the orbit ends, never as an empty string
    assert ("continuation.end_low" in ds.attrs) == ends
    _no_errors(_written(ds, tmp_path, "continuation.nc"))


def test_tracers_files(tmp_path):
    from filsim.mixing.bench import bench_spec, run_bench
    from filsim.mixing.study import analyse_mixing, run_tracers

    scene = {
        "filament": {"n_beads": N, "bead_diameter": 0.005},
        "initial": {"perturbation": {"amplitude": 1.0e-3}},
        "integrator": {"rtol": 1.0e-5, "atol": 1.0e-5},
    }
    spec = {"mubar": 6.7e7, "sigma": 0.75, "spin_up_periods": 1, "periods": 2}
    spec.update(n_rings=1, per_ring=4, n_groups=2, n_blocks=1, tail_k_min=2, gof_samples=2)
    run = run_tracers(scene, spec)
    assert "tracers.initial" not in run.attrs  # None is left out
    _no_errors(_written(run, tmp_path, "mixing_run.nc"))
    _no_errors(_written(analyse_mixing(run, spec), tmp_path, "mixing.nc"))
    cases = [{"controller": "standard"}]
    bench = run_bench(
        scene,
        bench_spec(
            dict(
                spec, bench={"periods": 1, "warm_periods": 0, "velocity_repeats": 1, "cases": cases}
            )
        ),
    )
    _no_errors(_written(bench, tmp_path, "tracers_bench.nc"))


def test_bench_file(scene, tmp_path):
    ds = stiffness_study(scene, [3.0e4], ["rodas4"], 1e-5, warm_periods=0, budget_s=10.0)
    _no_errors(_written(ds, tmp_path, "stiffness.nc"))


def test_profile_file(scene, tmp_path):
    from filsim.studies.profile import step_profile

    ds = step_profile(scene, 1e-5, warm_periods=0, repeats=1, loops=5)
    _no_errors(_written(ds, tmp_path, "profile.nc"))
