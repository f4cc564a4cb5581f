"""Per-point settings of the cycle search (filsim.workflow.cycles_params) and the
grouping of short runs into jobs (filsim.workflow.run_batches) and the mixing studies
of the tracers section (filsim.mixing.study.mixing_points)."""

from __future__ import annotations

import numpy as np
import pytest

from filsim.mixing.study import mixing_points, run_spec
from filsim.workflow import cycles_params, run_batches

CYCLES = {
    "search": {"p_max": 3, "max_per_period": 1, "tol": 1e-9},
    "points": [
        {"sigma": 1.0, "mubar": 1.67e6, "search": {"p_max": 6, "max_per_period": 2}},
    ],
}


def test_the_matching_point_gets_its_override_and_the_others_the_search():
    assert cycles_params(CYCLES, "1", "1.67e+06") == {"max_per_period": 2, "p_max": 6, "tol": 1e-9}
    # numbers and file-name labels name the same point
    assert cycles_params(CYCLES, 1.0, 1670000.0) == cycles_params(CYCLES, "1", "1.67e+06")
    assert cycles_params(CYCLES, "1", "2.23e+06") == CYCLES["search"]
    assert cycles_params(CYCLES, "0.75", "1.67e+06") == CYCLES["search"]
    # a stage the common search leaves off can be switched on at one point
    polish = {**CYCLES, "points": [{"sigma": 1, "mubar": 1.67e6, "search": {"polish_iter": 2}}]}
    assert cycles_params(polish, "1", "1.67e+06")["polish_iter"] == 2
    assert "polish_iter" not in cycles_params(polish, "1", "2.23e+06")
    # no points at all
    assert cycles_params({"search": {"p_max": 3}}, "1", "3.35e+05") == {"p_max": 3}


def test_a_point_named_twice_is_refused():
    # a bad key or value in an override is the schema's to refuse
    # (tests/test_config_schema.py::test_a_points_search_is_checked_by_the_same_schema)
    twice = {**CYCLES, "points": CYCLES["points"] * 2}
    with pytest.raises(ValueError, match="twice"):
        cycles_params(twice, "1", "1.67e+06")


def _runs(values, group="base"):
    return [(group, v, (group, v)) for v in values]


def test_runs_share_a_job_by_group_and_bin_and_at_most_runs_per_job():
    values = [1.0e4, 2.0e4, 5.0e4, 9.9e4, 1.0e5, 3.0e5]
    jobs = run_batches(_runs(values) + _runs(values, "fine"), bin_decades=1.0, runs_per_job=8)
    # [1e4, 1e5) and [1e5, 1e6) per group, each in mubar order
    assert jobs == [
        [("base", v) for v in values[:4]],
        [("base", v) for v in values[4:]],
        [("fine", v) for v in values[:4]],
        [("fine", v) for v in values[4:]],
    ]
    # a full bin is cut into as few jobs of nearly equal size as the cap allows
    dense = list(np.geomspace(1.0e5, 9.0e5, 19))
    sizes = [len(job) for job in run_batches(_runs(dense), bin_decades=1.0, runs_per_job=8)]
    assert sizes == [6, 7, 6]
    # every run in exactly one job
    flat = [
        item for job in run_batches(_runs(dense), bin_decades=0.1, runs_per_job=3) for item in job
    ]
    assert sorted(flat) == sorted(("base", v) for v in dense)


def test_a_value_added_changes_the_jobs_of_its_own_bin_only():
    values = list(np.geomspace(1.0e4, 1.0e7, 40))
    before = run_batches(_runs(values), bin_decades=0.5, runs_per_job=4)
    after = run_batches(_runs([*values, 3.3e5]), bin_decades=0.5, runs_per_job=4)
    changed = [job for job in after if job not in before]
    assert changed and all(1.0e5 * 10**0.5 <= v < 1.0e6 for job in changed for _, v in job)
    gone = [job for job in before if job not in after]
    assert all(1.0e5 * 10**0.5 <= v < 1.0e6 for job in gone for _, v in job)


def test_bad_batching_settings_are_refused():
    with pytest.raises(ValueError, match="bin_decades"):
        run_batches(_runs([1.0e5]), bin_decades=0.0, runs_per_job=8)
    with pytest.raises(ValueError, match="runs_per_job"):
        run_batches(_runs([1.0e5]), bin_decades=1.0, runs_per_job=0)


def test_every_mixing_point_is_the_section_at_its_own_point(tmp_path):
    start = tmp_path / "start.nc"
    start.write_bytes(b"")
    tracers = {
        "mubar": 6.7e7,
        "sigma": 0.75,
        "initial": str(start),
        "periods": 64,
        "bench": {"periods": 1},
        "points": [
            {"sigma": 0.75, "mubar": 1.67e6},
            {"sigma": 1.0, "mubar": 3.35e5, "initial": "a.nc"},
        ],
    }
    own, first, second = mixing_points(tracers)
    assert (own["suffix"], own["dir"]) == ("", "")
    assert (first["suffix"], first["dir"]) == (
        "_sigma0.75_mubar1.67e+06",
        "sigma0.75_mubar1.67e+06/",
    )
    # the point's mubar and sigma, the section's other settings, and no start file of
    # another point's unless given
    assert own["spec"]["initial"] == str(start)
    assert run_spec(first["spec"]) == {**run_spec(own["spec"]), "mubar": 1.67e6, "initial": None}
    assert second["spec"]["initial"] == "a.nc" and second["spec"]["periods"] == 64
    assert "points" not in own["spec"]
    # a section without points is one study
    assert len(mixing_points({"mubar": 6.7e7, "sigma": 0.75})) == 1
    twice = {**tracers, "points": [tracers["points"][0]] * 2}
    with pytest.raises(ValueError, match="twice"):
        mixing_points(twice)
