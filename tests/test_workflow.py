"""The Snakemake workflow: config validation, DAG, and the smoke run end to end."""

from __future__ import annotations

import csv
import importlib.util
import os
import re
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import pytest
import xarray as xr
import yaml
from cf_checks import assert_cf_attributes, checker_messages

ROOT = Path(__file__).resolve().parents[1]
SNAKEMAKE = [sys.executable, "-m", "snakemake"]
UMASK = os.umask(0o022)
os.umask(UMASK)


def _copy_project(dest: Path) -> Path:
    for name in ("Snakefile", "config", "workflow"):
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(src, dest / name)
        else:
            shutil.copy(src, dest / name)
    return dest


def _run(args, cwd, check=True):
    proc = subprocess.run(SNAKEMAKE + args, cwd=cwd, capture_output=True, text=True)
    if check and proc.returncode != 0:
        raise AssertionError(f"snakemake {' '.join(args)} failed:\n{proc.stdout}\n{proc.stderr}")
    return proc


def test_config_files_pass_schema():
    import yaml
    from snakemake.utils import validate

    schema = ROOT / "workflow" / "schemas" / "config.schema.yaml"
    for name in ("config.yaml", "smoke.yaml"):
        cfg = yaml.safe_load((ROOT / "config" / name).read_text())
        validate(cfg, str(schema))


def test_optional_cycle_stages_validate_and_stay_absent_when_left_out():
    """The commented-out Newton-Picard and polish keys of config.yaml validate when
    switched on, bad values are rejected, and left out they get no default (so the
    cycle jobs' params, and their results, stay those of the run without them)."""
    import copy

    import yaml
    from snakemake.exceptions import WorkflowError
    from snakemake.utils import validate

    schema = str(ROOT / "workflow" / "schemas" / "config.schema.yaml")
    text = (ROOT / "config" / "config.yaml").read_text()
    cfg = yaml.safe_load(text)
    validate(cfg, schema)
    assert not {"polish_iter", "picard_iter", "picard_basis"} & set(cfg["cycles"]["search"])
    on = copy.deepcopy(cfg)
    for key in ("polish_iter", "picard_iter", "picard_basis"):
        line = next(li for li in text.splitlines() if li.strip().startswith(f"# {key}:"))
        on["cycles"]["search"][key] = int(line.split(":")[1].split("#")[0])
    validate(on, schema)
    on["cycles"]["search"]["picard_basis"] = 0
    with pytest.raises(WorkflowError):
        validate(on, schema)


def test_bad_config_value_is_named(tmp_path):
    project = _copy_project(tmp_path)
    bad = project / "config" / "bad.yaml"
    bad.write_text("grid:\n  mubar: [-1.0]\n  sigma: [1.0]\n")
    proc = _run(["-n", "--configfile", "config/bad.yaml"], project, check=False)
    assert proc.returncode != 0
    assert "-1.0" in proc.stdout + proc.stderr


def test_bad_scene_value_is_named(tmp_path):
    project = _copy_project(tmp_path)
    bad = project / "config" / "bad.yaml"
    bad.write_text("scene:\n  filament:\n    n_beads: 2\n")
    proc = _run(["-n", "--configfile", "config/bad.yaml"], project, check=False)
    assert proc.returncode != 0
    assert "filament.n_beads" in proc.stdout + proc.stderr


# keys that set how much a stage computes
SIZE_KEYS = {
    "periods", "spin_up_periods", "extend", "extend_periods", "transient", "max_iter",
    "first_iter", "stall_iter", "relax_periods", "picard_iter", "polish_iter", "floquet",
    "p_max", "max_per_period", "max_period", "lyapunov_periods", "n_rings", "per_ring",
    "n_boot", "keep", "num", "n_beads", "repeats", "warm_periods", "max_shapes",
}  # fmt: skip


def _size_paths(node, prefix=()):
    if isinstance(node, dict):
        for key, value in node.items():
            if key in SIZE_KEYS and not isinstance(value, dict):
                yield (*prefix, key)
            yield from _size_paths(value, (*prefix, key))


def test_smoke_config_sets_every_stage_size():
    """Snakemake lays smoke.yaml over config.yaml: a size the smoke leaves out is the
    paper's (the smoke continuation once integrated 4400 periods that way)."""
    paper = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    smoke = smoke_config()
    missing = []
    for path in _size_paths(paper):
        node = smoke
        for key in path:
            node = node.get(key) if isinstance(node, dict) else None
        if node is None:
            missing.append(".".join(path))
    assert missing == []
    assert smoke["cycles"]["continuation"]["extend"] == 0


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        # YAML 1.1 reads 3.35e5 as text: the hint quotes it and its fix, as for a scene key
        (
            "grid:\n  mubar: [3.35e5]\n  sigma: [1.0]\n",
            "filsim: config: grid.mubar[0] = '3.35e5': must be of type number "
            "(YAML reads 3.35e5 as text; write 3.35e+5)",
        ),
        (
            "scene:\n  filament:\n    mubar: 6.7e7\n",
            "filsim: config: scene.filament.mubar = '6.7e7': must be of type number or null "
            "(YAML reads 6.7e7 as text; write 6.7e+7)",
        ),
        # a scene error names the config key, not the rule file that built the scene
        (
            "scene:\n  filament:\n    n_beads: 2\n",
            "filsim: config: scene.filament.n_beads = 2: must be >= 3",
        ),
        (
            "scene:\n  filament:\n    bead_diameter: 0.5\n",
            "filsim: config: scene.filament.bead_diameter = 0.5: must not exceed",
        ),
    ],
)
def test_config_mistake_is_one_line_naming_the_key(tmp_path, text, expected):
    project = _copy_project(tmp_path)
    (project / "config" / "bad.yaml").write_text(text)
    proc = _run(["-n", "--configfile", "config/bad.yaml"], project, check=False)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    lines = [line for line in proc.stderr.splitlines() if line.startswith("filsim")]
    assert len(lines) == 1 and lines[0].startswith(expected), proc.stderr
    for noise in ("Traceback", "ValidationError", ".smk", "WorkflowError"):
        assert noise not in proc.stdout + proc.stderr, noise


def test_slurm_profile_resolves(tmp_path):
    project = _copy_project(tmp_path)
    proc = _run(
        ["-n", "--profile", "workflow/profiles/slurm", "--configfile", "config/smoke.yaml"],
        project,
    )
    jobs = _job_counts(proc)
    assert jobs["simulate"] == 2 and jobs["phase_runs"] == 10 and jobs["all"] == 1


def test_lint_is_clean():
    proc = _run(["--lint", "--configfile", "config/smoke.yaml"], ROOT, check=False)
    assert proc.returncode == 0, proc.stdout + proc.stderr


@pytest.mark.parametrize(
    "tool",
    [
        ["ruff", "check", "."],
        ["ruff", "format", "--check", "."],
        ["snakefmt", "--check", "Snakefile", "workflow"],
    ],
)
def test_code_style(tool):
    exe = Path(sys.executable).with_name(tool[0])
    proc = subprocess.run([str(exe), *tool[1:]], cwd=ROOT, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr


@pytest.mark.slow
def test_smoke_workflow_through_a_real_slurm_cluster(tmp_path):
    """The smoke workflow, submitted with the SLURM profile to a single-node cluster
    started here (slurm-wlm): every job goes through sbatch, and the outputs are
    those of a local run."""
    from slurm_cluster import available, single_node_cluster

    reason = available()
    if reason:
        pytest.skip(f"no SLURM cluster can be started: {reason}")
    (tmp_path / "project").mkdir()
    project = _copy_project(tmp_path / "project")
    with single_node_cluster(tmp_path / "slurm") as env:
        args = [
            "--profile",
            "workflow/profiles/slurm",
            "--configfile",
            "config/smoke.yaml",
            "--slurm-no-account",
            "--slurm-status-command",
            "squeue",
            "--slurm-init-seconds-before-status-checks",
            "5",
            "--default-resources",
            "slurm_partition=debug",
            "runtime=30",
            "mem_mb=1000",
            "cpus_per_task=1",
            "--jobs",
            "4",
        ]
        proc = subprocess.run(
            SNAKEMAKE + args, cwd=project, capture_output=True, text=True, env=env, timeout=3000
        )
        assert proc.returncode == 0, proc.stdout[-5000:] + proc.stderr[-5000:]
        queue = subprocess.run(
            ["squeue", "-h", "-t", "all", "-o", "%j %T"], env=env, capture_output=True, text=True
        ).stdout.split("\n")
    completed = [line for line in queue if line.strip().endswith("COMPLETED")]
    jobs = _job_counts(_run(["-n", "-F", "--configfile", "config/smoke.yaml"], project))
    # every job but the local target rule ran on the cluster
    assert len(completed) == sum(jobs.values()) - jobs["all"]
    assert (project / "results" / "tables" / "table2_cycles.csv").is_file()
    assert (project / "results" / "figures" / "fig2a_phase_diagram.png").is_file()
    dry = _run(["-n", "--configfile", "config/smoke.yaml"], project)
    assert "Nothing to be done" in dry.stdout + dry.stderr


def test_smoke_workflow_end_to_end(tmp_path):
    project = _copy_project(tmp_path)
    _run(["--cores", "2", "--configfile", "config/smoke.yaml"], project)
    runs = sorted((project / "results" / "runs").rglob("*.nc"))
    # the two grid points (fig. 4's runs are the phase grid's kind, in results/theta)
    assert [p.name for p in runs] == ["mubar33500.nc", "mubar335000.nc"]
    for path in runs:
        with xr.open_dataset(path) as ds:
            assert ds.attrs["status"] == 0
            assert ds.sizes["strobe"] == 11
            assert int(ds.attrs["filament.n_beads"]) == 16
    # the phase grid: every point with its base, long and variant labels
    with xr.open_dataset(project / "results" / "phases.nc") as ds:
        assert ds.sizes == {"variant": 6, "sigma": 1, "mubar": 2}
        assert list(ds["variant"].values) == ["base", "long", "coarse", "fine", "tight", "noise"]
        assert list(ds["n_beads"].sel(variant=["base", "coarse", "fine"]).values[:, 0, 0]) == [
            16,
            8,
            32,
        ]
        assert list(ds["run_periods"].sel(variant=["base", "long", "tight"]).values[:, 0, 0]) == [
            20,
            20,
            10,
        ]
        assert set(ds["phase_code"].values.ravel()) <= set(range(5))
        assert set(ds["run_phase_code"].values.ravel()) <= set(range(5))
    # the base run's label alone, per point, as a single run's classification
    with xr.open_dataset(project / "results" / "phases" / "sigma1" / "mubar335000.nc") as ds:
        assert ds.attrs["variant"] == "base" and ds.attrs["run_periods"] == 10
    for name in (
        "phase_robustness",
        "phase_buckling",
        "phase_tolerance",
        "bifurcation_periods",
        "bifurcation_window",
    ):
        assert (project / "results" / "tables" / f"{name}.csv").is_file()
        assert (project / "results" / "tables" / f"{name}.md").read_text().startswith("# ")
    with xr.open_dataset(project / "results" / "theta" / "sigma1_zoom.nc") as ds:
        assert ds.sizes["mubar"] == 2 and ds.attrs["integrator.method"] == "ndf"
    for name in (
        "fig1_setup",
        "fig2a_phase_diagram",
        "fig2a_drag_comparison",
        "fig2b_leading_period",
        "fig3ab_orbit",
        "fig3c_theta_map",
        "fig4_bifurcation",
        "fig4_theta_return_maps",
        "fig5ab_tracers",
        "fig5c_msd",
    ):
        assert (project / "results" / "figures" / f"{name}.png").is_file()
    assert (project / "results" / "figures" / "continuation.pdf").is_file()
    assert (project / "results" / "figures" / "table2_classes.png").is_file()
    assert (project / "results" / "figures" / "branches" / "sigma1.png").is_file()
    with xr.open_dataset(project / "results" / "branches" / "sigma1.nc") as ds:
        # the smoke's first row holds the straight fixed point: skipped, with its reason
        assert ds.sizes["branch"] == 0 and ds.sizes["start"] >= 1
        assert str(ds["start_status"].values[0]).startswith("skipped: the straight")
    with open(project / "results" / "tables" / "branch_summary.csv") as fh:
        summary = list(csv.DictReader(fh))
    assert summary and summary[0]["status"].startswith("skipped: the straight")
    assert "arclength system is singular" in summary[0]["end"]
    with xr.open_dataset(project / "results" / "continuation" / "continuation.nc") as ds:
        # the smoke's straight fixed point is followed to the end of its range
        assert "continuation.end_low" not in ds.attrs and ds.sizes["value"] >= 2
        assert float(ds["mubar"].values[-1]) == smoke_config()["cycles"]["continuation"]["to"]
    drag_rows = (project / "results" / "tables" / "drag_comparison.csv").read_text().splitlines()
    assert drag_rows[0].startswith("mubar,sigma,phase_local,")
    assert len(drag_rows) == 1 + len(smoke_config()["drag_comparison"]["points"])
    shapes = sorted((project / "results" / "figures" / "shapes").rglob("*.png"))
    assert len(shapes) == 2
    for study in ("work_precision", "spatial", "stiffness"):
        assert (project / "results" / "figures" / "bench" / f"{study}.pdf").is_file()
        with xr.open_dataset(project / "results" / "bench" / f"{study}.nc") as ds:
            assert "filsim_version" in ds.attrs
    # every NetCDF output follows CF and ACDD: the checker finds no error
    outputs = sorted((project / "results").rglob("*.nc"))
    assert len(outputs) >= 15
    for path in outputs:
        assert_cf_attributes(xr.load_dataset(path))
        if importlib.util.find_spec("compliance_checker"):
            assert checker_messages(path)["errors"] == [], path
        # new files get 0666 less the umask (0644 under the usual 022), not mkstemp's 0600
        assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~UMASK, path
    # every job's log says something, and no progress bar was drawn into one
    logs = sorted((project / "results" / "logs").rglob("*.log"))
    # every job but `all` has a log, and every run and point of a batch its own too
    batched = [*(project / "results" / "phase_grid" / "runs").rglob("*.nc")]
    batched += [*(project / "results" / "theta" / "runs").rglob("*.nc")]
    batched += [*(project / "results" / "phase_grid" / "labels").rglob("*.nc")]
    assert len(logs) == _job_total(project) - 1 + len(batched)
    for log in logs:
        text = log.read_text()
        assert text.strip(), f"{log} is empty"
        assert "\r" not in text, f"{log} holds carriage returns"
        assert text.splitlines()[-1].startswith("done in "), log
    # one line per tenth of a run, not one per redraw
    run_log = (project / "results" / "logs" / "simulate" / "sigma1" / "mubar33500.log").read_text()
    assert 10 <= len(run_log.splitlines()) <= 20

    # every figure and table has a report page with its caption, and the snapshot
    # (in results/published for the smoke config) holds every table with its provenance
    pages = project / "results" / "report"
    for name in ("fig2a_phase_diagram", "tables/table2_vs_paper", "tables/phase_robustness"):
        page = (pages / f"{name}.html").read_text()
        assert "<h1>" in page and "class='caption'" in page
    assert "data:image/png;base64," in (pages / "fig2a_phase_diagram.html").read_text()
    published = project / "results" / "published"
    for name in ("table1_parameters", "table2_cycles", "table2_vs_paper", "phase_robustness"):
        assert (published / f"{name}.csv").read_bytes() == (
            project / "results" / "tables" / f"{name}.csv"
        ).read_bytes()
        assert "config/config.yaml + config/smoke.yaml" in (published / f"{name}.md").read_text()
    provenance = yaml.safe_load((published / "provenance.yaml").read_text())
    assert provenance["configfiles"] == ["config/config.yaml", "config/smoke.yaml"]
    assert provenance["config"]["grid"] == smoke_config()["grid"]
    # every cell's straight fixed point, and table II's period 1 stating it
    for path in sorted((project / "results" / "straight").glob("sigma*/mubar*.nc")):
        ds = xr.open_dataset(path)
        assert_cf_attributes(ds)
        assert ds.sizes["orientation"] == 8 and bool(ds["held"].values[0])
        ds.close()
    with open(project / "results" / "tables" / "table2_entries.csv") as fh:
        period_one = [r for r in csv.DictReader(fh) if r["period"] == "1"]
    assert period_one and all(r["straight"] for r in period_one)
    assert len(list((project / "results" / "straight").glob("sigma*/mubar*.nc"))) == 2
    _check_claims_ledger(project / "results")
    # the report renders every figure with its caption, and the ledger
    _run(["--report", "results/report.html", "--configfile", "config/smoke.yaml"], project)
    assert (project / "results" / "report.html").stat().st_size > 10_000
    report_html = (project / "results" / "report.html").read_text()
    assert "results/claims.html" in report_html and "0. The paper" in report_html
    for name in ("fig2a_phase_diagram.html", "table2_vs_paper.html", "drag_comparison.html"):
        assert name in report_html

    # a second run has nothing to do
    proc = _run(["-n", "--configfile", "config/smoke.yaml"], project)
    assert "Nothing to be done" in proc.stdout + proc.stderr

    # changing one grid value schedules exactly the jobs that value reaches
    smoke = yaml.safe_load((project / "config" / "smoke.yaml").read_text())
    smoke["grid"]["mubar"] = [3.35e4, 1.0e6]
    (project / "config" / "changed.yaml").write_text(yaml.safe_dump(smoke, sort_keys=True))
    jobs = _job_counts(_run(["-n", "--configfile", "config/changed.yaml"], project))
    assert jobs == {
        "simulate": 1,
        "phase_runs": 5,
        "phase_labels": 1,
        "phase_robustness": 1,
        "shapes_figure": 1,
        "phase_diagram_figure": 1,
        "bifurcation_figure": 1,
        "table1": 1,
        "cycles": 1,
        "straight": 1,
        "table2": 1,
        "leading_period_figure": 1,
        "claims": 1,
        "report_pages": 1,
        "publish": 1,
        "table2_classes_figure": 1,
        "branches": 1,
        "branch_summary": 1,
        "branch_figure": 1,
        "all": 1,
    }

    # a search setting for one point reruns that point's search only
    smoke = yaml.safe_load((project / "config" / "smoke.yaml").read_text())
    smoke["cycles"]["points"] = [{"sigma": 1.0, "mubar": 3.35e5, "search": {"p_max": 2}}]
    (project / "config" / "changed.yaml").write_text(yaml.safe_dump(smoke, sort_keys=True))
    jobs = _job_counts(_run(["-n", "--configfile", "config/changed.yaml"], project))
    assert jobs == {
        "cycles": 1,
        "table2": 1,
        "leading_period_figure": 1,
        "claims": 1,
        "report_pages": 1,
        "publish": 1,
        "table2_classes_figure": 1,
        "branches": 1,
        "branch_summary": 1,
        "branch_figure": 1,
        "all": 1,
    }
    # a key the search does not have stops the DAG; a point off the grid is reported
    smoke["cycles"]["points"] = [{"sigma": 1.0, "mubar": 3.35e4, "search": {"p_mx": 2}}]
    (project / "config" / "bad.yaml").write_text(yaml.safe_dump(smoke, sort_keys=True))
    proc = _run(["-n", "--configfile", "config/bad.yaml"], project, check=False)
    assert proc.returncode != 0 and "p_mx" in proc.stdout + proc.stderr
    smoke["cycles"]["points"] = [{"sigma": 0.5, "mubar": 3.35e4, "search": {"p_max": 2}}]
    (project / "config" / "bad.yaml").write_text(yaml.safe_dump(smoke, sort_keys=True))
    proc = _run(["-n", "--configfile", "config/bad.yaml"], project)
    assert "is not a grid point" in proc.stderr
    assert "Nothing to be done" in proc.stdout + proc.stderr

    # changing a classification parameter reruns the classification, not the runs
    smoke = yaml.safe_load((project / "config" / "smoke.yaml").read_text())
    smoke["phases"]["tol"] = 0.05
    (project / "config" / "changed.yaml").write_text(yaml.safe_dump(smoke, sort_keys=True))
    jobs = _job_counts(_run(["-n", "--configfile", "config/changed.yaml"], project))
    assert jobs == {
        "phase_labels": 2,
        "phase_robustness": 1,
        "phase_diagram_figure": 1,
        "bifurcation": 1,
        "bifurcation_zoom": 1,
        "bifurcation_figure": 1,
        "theta_return_map_figure": 1,
        "branch_figure": 1,  # drawn over fig. 4's Theta, which the labels' tolerance sets
        "tolerance_study": 1,
        "drag_comparison": 1,
        "drag_comparison_figure": 1,
        "drag_table": 1,
        "claims": 1,
        "report_pages": 1,
        "publish": 1,
        "all": 1,
    }


def _check_claims_ledger(results: Path) -> None:
    """The smoke workflow writes the ledger of the paper's claims with every row filled;
    the claims whose results files the smoke config writes are judged, not untested."""
    import csv

    from filsim.report.ledger import COLUMNS, STATUSES

    with (results / "claims.csv").open() as stream:
        rows = list(csv.DictReader(stream))
    assert len(rows) >= 18 and len({r["id"] for r in rows}) == len(rows)
    for row in rows:
        assert set(row) == set(COLUMNS) and all(row[k] for k in COLUMNS), row
        assert row["status"] in STATUSES, row
    judged = {r["id"] for r in rows if r["status"] != "untested"}
    assert {
        "phases-five",
        "no-self-crossing",
        "rp-no-period3",
        "cost-scaling",
        "buckling-compression",
        "table2-period1",
        "leading-period",
        "orbits-unstable",
    } <= judged, rows
    # the point-specific claims are the paper's points, which the smoke grid lacks
    assert "fig3-period3" not in judged
    summary = (results / "claims_summary.md").read_text()
    assert "(docs/results/claims.md)" in summary
    for status in STATUSES:
        count = sum(r["status"] == status for r in rows)
        assert f"| {status} | {count} |" in summary
    ledger_md = (results / "claims.md").read_text()
    assert all(r["id"] in ledger_md for r in rows)
    assert (results / "claims.html").stat().st_size > 1000


def smoke_config() -> dict:
    return yaml.safe_load((ROOT / "config" / "smoke.yaml").read_text())


def _job_total(project: Path) -> int:
    """Jobs of the smoke workflow from scratch (a forced dry run)."""
    proc = _run(["-n", "-F", "--configfile", "config/smoke.yaml"], project)
    return sum(_job_counts(proc).values())


def _job_counts(proc) -> dict[str, int]:
    """Parse the 'Job stats' table of a dry run; the generated rules of run batches
    (phase_runs_0, phase_runs_1, ...) count under one name (phase_runs; theta_runs and
    phase_labels too)."""
    lines = (proc.stdout + proc.stderr).splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("Job stats"))
    counts = {}
    for line in lines[start + 3 :]:
        parts = line.split()
        if len(parts) != 2 or parts[0] == "total":
            break
        name = re.sub(r"^(phase_runs|theta_runs|phase_labels)_[0-9]+$", r"\1", parts[0])
        counts[name] = counts.get(name, 0) + int(parts[1])
    return counts
