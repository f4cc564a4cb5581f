"""The command line, end to end: `filsim simulate | plot | methods`."""

from __future__ import annotations

import numpy as np
import pytest

import filsim.simulate as simulate_module
from filsim.cli import main
from filsim.integrate import METHODS
from filsim.io import read_run

SIMULATE = ["simulate", "--mubar", "3.35e5", "--sigma", "1", "--periods", "2", "--n-beads", "32"]
SMALL = ["--set", "filament.bead_diameter=0.005"]


def test_simulate_writes_a_run_with_its_parameters(tmp_path, capsys):
    out = tmp_path / "x.nc"
    assert main([*SIMULATE, *SMALL, "-o", str(out)]) == 0
    ds = read_run(out)
    assert ds["position"].shape == (3, 32, 2)
    assert np.all(np.isfinite(ds["position"].values))
    attrs = ds.attrs
    assert attrs["filament.mubar"] == 3.35e5
    assert attrs["flow.sigma"] == 1.0
    assert attrs["filament.n_beads"] == 32
    assert attrs["filament.bead_diameter"] == 0.005
    assert attrs["record.periods"] == 2
    assert attrs["integrator"] == "auto" and attrs["counter.n_steps"] > 0
    assert attrs["integrator.method_resolved"] == "ndf"
    assert "git_revision" in attrs and "filsim_version" in attrs
    err = capsys.readouterr().err
    assert "mubar=3.35e+05" in err and f"wrote {out}" in err
    assert [p.name for p in tmp_path.iterdir()] == ["x.nc"]  # no temporary left


def test_quiet_run_with_options_and_continuation(tmp_path, capsys):
    first = tmp_path / "first.nc"
    args = ["simulate", "--n-beads", "16", "--mubar", "3e4", "--periods", "1", "-q"]
    options = ["--method", "rodas3", "--rtol", "1e-7", "--atol", "1e-9"]
    assert main([*args, *options, "-o", str(first)]) == 0
    assert capsys.readouterr().err == ""
    ds = read_run(first)
    assert ds.attrs["integrator"] == "rodas3" and ds.attrs["integrator.rtol"] == 1e-7
    # --initial continues from the last period end of a run
    second = tmp_path / "second.nc"
    assert main([*args, "--initial", str(first), "-o", str(second)]) == 0
    continued = read_run(second)
    np.testing.assert_array_equal(
        continued["position"].isel(strobe=0).values, ds["position"].isel(strobe=-1).values
    )
    assert continued.attrs["initial.kind"] == "file"


@pytest.mark.parametrize(
    "argv",
    [["--help"], ["simulate", "--help"], ["plot", "--help"], ["methods", "--help"]],
)
def test_help_texts(argv, capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    assert exit_info.value.code == 0
    text = capsys.readouterr().out
    assert "usage: filsim" in text
    if argv[0] == "simulate":
        assert "examples:" in text and "--set KEY=VALUE" in text and "--mubar" in text
    if argv[0] == "--help":
        assert all(cmd in text for cmd in ("simulate", "plot", "methods"))


def test_methods_lists_every_registered_integrator(capsys):
    assert main(["methods"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == len(METHODS)
    for name, method in METHODS.items():
        line = next(line for line in lines if line.split()[0] == name)
        assert f"order {method.order}" in line
        assert ("implicit" if method.implicit else "explicit") in line


def test_plot_writes_a_png(tmp_path):
    run = tmp_path / "run.nc"
    assert main(["simulate", "--n-beads", "16", "--mubar", "3e4", "-q", "-o", str(run)]) == 0
    figure = tmp_path / "figs" / "run.png"
    assert main(["plot", str(run), "-o", str(figure), "--max-shapes", "3"]) == 0
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert figure.stat().st_size > 10_000
    assert sorted(p.name for p in figure.parent.iterdir()) == ["run.png"]


@pytest.mark.parametrize(
    ("extra", "expected"),
    [
        (["--set", "filament.n_beads=2"], "filament.n_beads = 2: must be >= 3"),
        (["--set", "filament.bending_modulus=-1"], "filament.bending_modulus = -1: must be > 0"),
        (["--set", "filament.bead_diameter=0.5"], "filament.bead_diameter = 0.5: must not exceed"),
        # a key set by a shortcut option is named by the option
        (["--sigma", "0"], "--sigma 0.0: must be > 0"),
        (["--mubar", "nan"], "--mubar nan: must be finite"),
        (["--mubar", "inf"], "--mubar inf: must be finite"),
        (["--periods", "-2"], "--periods -2: must be >= 1"),
        (["--periods", "0"], "--periods 0: must be >= 1"),
        (["--set", "filament.n_beads=.nan"], "filament.n_beads = nan: must be finite"),
        (["--set", "flow.bogus=1"], "flow.bogus = 1: unknown key; allowed: ['kind', 'shear_rate'"),
        (["--set", "bogus.key=1"], "bogus.key = 1: unknown scene section 'bogus'; allowed:"),
        (["--set", "flow.sigma"], "override 'flow.sigma': expected KEY=VALUE"),
        (["--set", "flow.sigma=[1"], "value is not valid YAML"),
        (["--method", "euler"], "--method euler: must be one of ['auto', 'cash_karp'"),
        (["--scene", "/nonexistent/scene.yaml"], "scene file '/nonexistent/scene.yaml': file does"),
        (["--initial", "/nonexistent/shape.csv"], "--initial /nonexistent/shape.csv: file does"),
    ],
)
def test_bad_input_exits_2_before_computing(extra, expected, tmp_path, capsys, monkeypatch):
    def must_not_run(*args, **kwargs):
        raise AssertionError("simulate() was called on bad input")

    monkeypatch.setattr(simulate_module, "simulate", must_not_run)
    out = tmp_path / "x.nc"
    # (no shortcuts besides the one under test: they are applied after --set)
    assert main(["simulate", "--periods", "1", *extra, "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("filsim: error: ")
    assert expected in err, err
    assert "Traceback" not in err
    assert not out.exists()


def _one_error_line(err: str) -> str:
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("filsim: error: "), err
    return lines[0]


def test_initial_file_that_is_no_shape_is_named_with_its_option(tmp_path, capsys):
    typo = tmp_path / "typo.yaml"
    typo.write_text("filament:\n  n_beads: 32\n")
    out = tmp_path / "x.nc"
    assert main(["simulate", "--periods", "1", "--initial", str(typo), "-o", str(out)]) == 2
    line = _one_error_line(capsys.readouterr().err)
    assert f"--initial {typo}: not a CSV of rows i,x,y[,z] nor a run .nc" in line
    bad_nc = tmp_path / "typo.nc"
    bad_nc.write_text("not NetCDF")
    assert main(["simulate", "--periods", "1", "--initial", str(bad_nc), "-o", str(out)]) == 2
    line = _one_error_line(capsys.readouterr().err)
    assert f"--initial {bad_nc}: not a readable NetCDF file" in line
    assert not out.exists()


def test_a_run_of_no_period_is_refused(tmp_path, capsys):
    out = tmp_path / "x.nc"
    assert main(["simulate", "--set", "record.periods=0", "-o", str(out)]) == 2
    assert "record.periods = 0: must be >= 1" in _one_error_line(capsys.readouterr().err)
    assert not out.exists()


def test_unknown_option_shows_the_subcommand_usage(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["simulate", "--mubr", "3e5", "-o", "x.nc"])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("usage: filsim simulate ")
    assert (
        "filsim simulate: error: unrecognized arguments: --mubr 3e5 (did you mean --mubar?)" in err
    )
    assert "COMMAND" not in err  # not the top-level usage


def test_plot_names_a_file_that_is_not_a_run(tmp_path, capsys):
    run = tmp_path / "run.nc"
    assert main(["simulate", "--n-beads", "16", "--mubar", "3e4", "-q", "-o", str(run)]) == 0
    text = tmp_path / "notes.txt"
    text.write_text("a text file\n")
    cut = tmp_path / "cut.nc"
    cut.write_bytes(run.read_bytes()[:3000])
    for path, reason in ((text, "Unknown file format"), (cut, "HDF error")):
        assert main(["plot", str(path), "-o", str(tmp_path / "f.png")]) == 2
        line = _one_error_line(capsys.readouterr().err)
        assert f"{path}: not a readable NetCDF file" in line and reason in line
    assert not (tmp_path / "f.png").exists()


@pytest.mark.parametrize(
    ("written", "fixed"), [("6.7e7", "6.7e+7"), ("1e-4", "1.0e-4"), ("2E3", "2.0e+3")]
)
def test_number_read_as_text_quotes_what_was_written(written, fixed, tmp_path, capsys):
    scene = tmp_path / "scene.yaml"
    scene.write_text(f"filament:\n  mubar: {written}\n")
    assert main(["simulate", "--scene", str(scene), "-o", str(tmp_path / "x.nc")]) == 2
    line = _one_error_line(capsys.readouterr().err)
    assert f"filament.mubar = '{written}': must be a number" in line
    assert f"YAML reads {written} as text; write {fixed}" in line


def test_bad_scene_file_exits_2(tmp_path, capsys):
    scene = tmp_path / "scene.yaml"
    scene.write_text("filament:\n  n_beads: 32\n  K: -16\n")
    assert main(["simulate", "--scene", str(scene), "-o", str(tmp_path / "x.nc")]) == 2
    assert "filament.K = -16: must be > 0" in capsys.readouterr().err


def test_plot_of_a_missing_run_exits_2(tmp_path, capsys):
    assert main(["plot", str(tmp_path / "none.nc"), "-o", str(tmp_path / "f.png")]) == 2
    assert "none.nc" in capsys.readouterr().err
    assert not (tmp_path / "f.png").exists()


def test_argument_errors_exit_2(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["simulate", "--n-beads", "many", "-o", "x.nc"])
    assert exit_info.value.code == 2
    assert "--n-beads" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exit_info:
        main(["simulate"])  # -o is required
    assert exit_info.value.code == 2


def test_failed_simulation_exits_1_and_keeps_the_partial_run(tmp_path, capsys):
    out = tmp_path / "x.nc"
    code = main([*SIMULATE, *SMALL, "--set", "integrator.max_steps=1", "-q", "-o", str(out)])
    assert code == 1
    err = capsys.readouterr().err
    assert "simulation failed" in err and "t =" in err and "step size" in err and "bead" in err
    # the partial run goes next to the output, which stays absent (never a complete-looking file)
    assert not out.exists()
    assert str(tmp_path / "x.failed.nc") in err
    ds = read_run(tmp_path / "x.failed.nc")
    assert ds.attrs["status"] != 0 and ds.sizes["strobe"] == 1
