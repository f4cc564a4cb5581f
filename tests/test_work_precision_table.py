"""The work-precision summary: per case and method, the cheapest tolerance that meets an
error target."""

from __future__ import annotations

import csv

import numpy as np
import xarray as xr

from filsim.report.tables import write_work_precision_table


def _bench_file(path):
    tols = [1e-5, 1e-6, 1e-7]
    # error at T/2 per (case, method, tol); cpu in s per period
    err = np.array(
        [[[3e-6, 8e-7, 9e-8], [2e-6, 1.5e-6, 4e-7]], [[5e-6, 2e-6, 1.1e-6], [1e-6, 2e-7, 3e-8]]]
    )
    cpu = np.array(
        [[[1e-3, 2e-3, 4e-3], [5e-3, 6e-3, 9e-3]], [[1e-3, 2e-3, 3e-3], [1e-2, 4e-3, 8e-3]]]
    )
    steps = np.arange(12).reshape(2, 2, 3) + 100
    dims = ("case", "method", "tol")
    ds = xr.Dataset(
        {"error_half": (dims, err), "cpu_time": (dims, cpu), "n_steps": (dims, steps)},
        coords={"case": ["a", "b"], "method": ["fast", "slow"], "tol": tols},
        attrs={"repeats": 3},
    )
    ds.to_netcdf(path)


def test_the_cheapest_tolerance_within_the_target_and_its_ratio(tmp_path):
    _bench_file(tmp_path / "wp.nc")
    rows = write_work_precision_table(
        tmp_path / "wp.nc", tmp_path / "s.csv", tmp_path / "s.md", targets=(1e-6,)
    )
    got = {(r["case"], r["method"]): r for r in rows}
    # case a: fast meets 1e-6 at 1e-6 (2 ms, cheaper than 1e-7), slow only at 1e-7 (9 ms)
    assert (got["a", "fast"]["cpu_ms"], got["a", "fast"]["tol"]) == ("2", "1e-06")
    assert got["a", "fast"]["steps"] == "101"
    assert (got["a", "slow"]["cpu_ms"], got["a", "slow"]["ratio_to_fastest"]) == ("9", "4.5")
    # case b: fast never gets within 1e-6; slow does at all three, cheapest at 1e-6
    assert got["b", "fast"]["cpu_ms"] == "" and got["b", "fast"]["ratio_to_fastest"] == ""
    assert (got["b", "slow"]["cpu_ms"], got["b", "slow"]["tol"]) == ("4", "1e-06")
    assert got["b", "slow"]["ratio_to_fastest"] == "1"
    with open(tmp_path / "s.csv") as stream:
        assert len(list(csv.DictReader(stream))) == 4
    md = (tmp_path / "s.md").read_text()
    assert "| a | 2 (1e-06) | 9 (1e-07) |" in md
    assert "| b | - | 4 (1e-06) |" in md
