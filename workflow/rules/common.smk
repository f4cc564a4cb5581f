# Shared pieces: config validation (defaults filled from the schema), the
# grid of (mubar, sigma) points, wildcard constraints and input functions.
import os
import sys
from pathlib import Path
from types import SimpleNamespace

from filsim.dynamics.phase_grid import (
    BASE,
    fill_log_grid,
    log_values,
    variant_names,
)
from filsim.workflow import (
    ConfigError,
    canonical,
    check_config_scenes,
    cycles_params,
    grid_label,
    point_scene,
    run_batches,
    validate_config,
)
from filsim.mixing.study import mixing_points
from filsim.report.pages import MIXING_FIGURES, REPORT_SECTIONS

# a config mistake stops here with one line naming its key (exit status 2), before
# any rule file builds a scene from it
try:
    validate_config(
        config, Path(workflow.basedir) / "workflow" / "schemas" / "config.schema.yaml"
    )
    check_config_scenes(config)
except ConfigError as err:
    print(f"filsim: {err}", file=sys.stderr)
    sys.exit(2)

SIGMAS = [grid_label(s) for s in config["grid"]["sigma"]]
MUBARS = [grid_label(m) for m in config["grid"]["mubar"]]
THETA_POINT = (
    grid_label(config["theta_map"]["sigma"]),
    grid_label(config["theta_map"]["mubar"]),
)
ORBIT_POINT = (
    grid_label(config["cycles"]["orbit_point"]["sigma"]),
    grid_label(config["cycles"]["orbit_point"]["mubar"]),
)
# per-point cycle-search settings: a bad key fails now, before any job runs; a
# point off the grid (e.g. from config.yaml under another grid) is only reported
for _point in config["cycles"]["points"]:
    _label = (grid_label(_point["sigma"]), grid_label(_point["mubar"]))
    cycles_params(config["cycles"], *_label)
    if _label not in {(s, m) for s in SIGMAS for m in MUBARS} | {ORBIT_POINT}:
        print(
            f"cycles.points: sigma {_label[0]}, mubar {_label[1]} is not a grid point; "
            "its search settings are unused",
            file=sys.stderr,
        )
# the mixing studies: the tracers section's own point, then tracers.points
MIXING_POINTS = mixing_points(config["tracers"])
BIFURCATION_SIGMA = grid_label(config["bifurcation"]["sigma"])
BIFURCATION_VALUES = log_values(**config["bifurcation"]["mubar"])
BIFURCATION_MUBARS = [grid_label(m) for m in BIFURCATION_VALUES]
ZOOM_VALUES = log_values(**config["bifurcation"]["zoom"])
ZOOM_MUBARS = [grid_label(m) for m in ZOOM_VALUES]
# fig. 2A's grid: table II's rows (grid.mubar) and fillers over table I's range
PHASE_GRID = config["phase_grid"]
PHASE_MUBAR_VALUES = fill_log_grid(config["grid"]["mubar"], **PHASE_GRID["mubar"])
PHASE_MUBARS = [grid_label(m) for m in PHASE_MUBAR_VALUES]
PHASE_SIGMAS = [grid_label(s) for s in PHASE_GRID["sigma"]]
PHASE_LABELS = variant_names(PHASE_GRID)  # base, long, then the variants
PHASE_RUNS = [BASE, *PHASE_GRID["variants"]]
TOLERANCE_STUDY = PHASE_GRID["tolerance_study"]
TOL_OF = {grid_label(t): t for t in TOLERANCE_STUDY["tolerances"]}
TOLERANCE_POINTS = [
    (grid_label(p["sigma"]), grid_label(p["mubar"])) for p in TOLERANCE_STUDY["points"]
]


def _by_label(*values):
    return {grid_label(v): v for v in values}


# Every (mubar, sigma) value the config names, by its file-name label: a run's
# scene takes the config's value itself, never one parsed back from a file name.
MUBAR_OF = _by_label(
    *config["grid"]["mubar"],
    *PHASE_MUBAR_VALUES,
    *BIFURCATION_VALUES,
    *ZOOM_VALUES,
    *[p["mubar"] for p in TOLERANCE_STUDY["points"]],
    config["theta_map"]["mubar"],
    config["cycles"]["orbit_point"]["mubar"],
    *[c["mubar"] for c in [config["cycles"].get("continuation")] if c],
)
SIGMA_OF = _by_label(
    *config["grid"]["sigma"],
    *PHASE_GRID["sigma"],
    *[p["sigma"] for p in TOLERANCE_STUDY["points"]],
    config["bifurcation"]["sigma"],
    config["theta_map"]["sigma"],
    config["cycles"]["orbit_point"]["sigma"],
    *[c["sigma"] for c in [config["cycles"].get("continuation")] if c],
)


def config_value(table, label, name):
    """The config's value whose file-name label is ``label`` (a run the config asks for)."""
    if label not in table:
        raise ValueError(
            f"{name} {label}: no such value in the config (grid, phase_grid, bifurcation, "
            "theta_map, cycles.orbit_point, cycles.continuation); known: "
            f"{sorted(table, key=float)}"
        )
    return table[label]


wildcard_constraints:
    sigma=r"[0-9.e+-]+",
    mubar=r"[0-9.e+-]+",
    tol=r"[0-9.e+-]+",
    variant="|".join(PHASE_RUNS),


def run_scene(wildcards):
    """The scene of one grid point: the base scene, the point, the run length."""
    return point_scene(
        config["scene"],
        mubar=config_value(MUBAR_OF, wildcards.mubar, "mubar"),
        sigma=config_value(SIGMA_OF, wildcards.sigma, "sigma"),
        periods=config["runs"]["periods"],
    )


def get_final_output():
    shapes = expand(
        "results/figures/shapes/sigma{sigma}/mubar{mubar}.{ext}",
        sigma=SIGMAS,
        mubar=MUBARS,
        ext=["png", "pdf"],
    )
    bench = (
        expand(
            "results/figures/bench/{study}.{ext}",
            study=[
                s
                for s in ("work_precision", "spatial", "stiffness", "profile")
                if s in config["bench"]
            ],
            ext=["png", "pdf"],
        )
        + (["results/tables/step_profile.csv"] if "profile" in config["bench"] else [])
        + (
            ["results/tables/work_precision_summary.csv"]
            if "work_precision" in config["bench"]
            else []
        )
    )
    figures = expand(
        "results/figures/{name}.{ext}",
        name=[
            "fig1_setup",
            "fig2a_phase_diagram",
            "fig2a_drag_comparison",
            "fig2b_leading_period",
            "table2_classes",
            "fig3ab_orbit",
            "fig3c_theta_map",
            "fig4_bifurcation",
            "fig4_theta_return_maps",
        ],
        ext=["png", "pdf"],
    )
    tables = expand(
        "results/tables/{name}.{ext}",
        name=["table1_parameters", "table2_cycles", "drag_comparison"],
        ext=["csv", "tex"],
    )
    tracers = expand("results/figures/tracers_bench.{ext}", ext=["png", "pdf"]) + [
        path
        for study in MIXING_POINTS
        for path in [
            *expand(
                "results/figures/{name}{suffix}.{ext}",
                name=MIXING_FIGURES.values(),
                suffix=study["suffix"],
                ext=["png", "pdf"],
            ),
            f"results/tables/mixing_summary{study['suffix']}.csv",
            f"results/tables/mixing_summary{study['suffix']}.md",
        ]
    ]
    comparison = ["results/tables/table2_vs_paper.csv"]
    phase_tables = expand(
        "results/tables/{name}.{ext}",
        name=[
            "phase_robustness",
            "phase_buckling",
            "phase_tolerance",
            "bifurcation_periods",
            "bifurcation_window",
        ],
        ext=["csv", "md"],
    )
    continuation = (
        ["results/figures/continuation.png", "results/figures/continuation.pdf"]
        if config["cycles"].get("continuation")
        else []
    )
    branches = (
        expand(
            "results/figures/branches/sigma{sigma}.{ext}",
            sigma=SIGMAS,
            ext=["png", "pdf"],
        )
        if config["cycles"].get("branches")
        else []
    )
    return (
        shapes
        + bench
        + figures
        + tables
        + comparison
        + phase_tables
        + tracers
        + continuation
        + branches
    )


# Results tables shown in the report (one page each, workflow/rules/report.smk)
# and copied by `rule publish` into the committed snapshot (workflow/rules/publish.smk).
# A rule file included before those two registers its table with publish_table().
PUBLISHED_TABLES = {}


def publish_table(
    name, csv, title, section, result, caption, md=None, report_page=True
):
    """Register the results table ``csv`` as ``name``: a report page titled ``title``
    in ``section`` (a key of REPORT_SECTIONS), listed as ``result`` and captioned by
    ``workflow/report/{caption}``, and ``{publish.dir}/{name}.csv`` and ``.md`` in
    the snapshot (``md``: a Markdown rendering that the table's own rule writes,
    used instead of one rendered from the CSV; ``report_page=False`` for a table whose
    rule marks its own files for the report)."""
    if section not in REPORT_SECTIONS:
        raise ValueError(
            f"publish_table({name!r}): section {section!r} is not one of {list(REPORT_SECTIONS)}"
        )
    PUBLISHED_TABLES[name] = dict(
        name=name,
        csv=csv,
        title=title,
        section=section,
        result=result,
        caption=caption,
        md=md,
        report_page=report_page,
    )


def publish_snapshot(tables, output, log):
    """Write the snapshot with this run's config files and values, and one log line.

    The config files are read here rather than passed as params, so that the same
    config under another file name reruns nothing."""
    from pathlib import Path

    from filsim.report.pages import write_snapshot
    from filsim.workflow import logged

    dest = Path(output[0]).parent
    # the Snakefile's configfile comes last in this list but is read first
    configfiles = [os.path.relpath(f) for f in reversed(workflow.configfiles)]
    with logged(log, output):
        record = write_snapshot(tables, dest, configfiles=configfiles, config=config)
        print(f"{len(record['tables'])} tables written to {dest}")


publish_table(
    "table1_parameters",
    "results/tables/table1_parameters.csv",
    "Table I: parameters of the simulation",
    "model",
    "Table I: parameters",
    "table1.rst",
)
publish_table(
    "phase_robustness",
    "results/tables/phase_robustness.csv",
    "Phase of each grid point (fig. 2A): the consensus and every robustness run's label",
    "phases",
    "Fig. 2A phase table",
    "phase_table.rst",
    md="results/tables/phase_robustness.md",
)
publish_table(
    "drag_comparison",
    "results/tables/drag_comparison.csv",
    "Phases with local and with Rotne-Prager drag",
    "phases",
    "Fig. 2A with Rotne-Prager drag, table",
    "drag_table.rst",
)
publish_table(
    "table2_cycles",
    "results/tables/table2_cycles.csv",
    "Table II: periods of the converged cycles of the stroboscopic map",
    "map",
    "Table II: cycles of the map",
    "table2.rst",
)
publish_table(
    "table2_entry_classes",
    "results/tables/table2_entry_classes.csv",
    "Table II entry by entry: how many entries in each class",
    "map",
    "Table II: entries per class",
    "table2_entry_classes.rst",
)
publish_table(
    "table2_entries",
    "results/tables/table2_entries.csv",
    "Table II entry by entry, each with its class and evidence",
    "map",
    "Table II: every entry classified",
    "table2_entries.rst",
)
publish_table(
    "table2_vs_paper",
    "results/tables/table2_vs_paper.csv",
    "Table II against the paper's, cell by cell",
    "map",
    "Table II: our cycles against the paper's",
    "table2_vs_paper.rst",
)

publish_table(
    "mixing_summary",
    "results/tables/mixing_summary.csv",
    "Mixing: the MSD slope, the tails and the window's state beside the paper's claims",
    "mixing",
    "Mixing summary",
    "mixing_summary.rst",
    md="results/tables/mixing_summary.md",
)
for _study in MIXING_POINTS[1:]:
    publish_table(
        f"mixing_summary{_study['suffix']}",
        f"results/tables/mixing_summary{_study['suffix']}.csv",
        "Mixing at sigma {sigma:g}, mubar {mubar:g} (tracers.points): the MSD slope, "
        "the tails and the window's state beside the paper's claims".format(
            **_study["spec"]
        ),
        "mixing",
        "Mixing summary, sigma {sigma:g}, mubar {mubar:g}".format(**_study["spec"]),
        "mixing_summary.rst",
        md=f"results/tables/mixing_summary{_study['suffix']}.md",
    )

if "work_precision" in config["bench"]:
    publish_table(
        "work_precision_summary",
        "results/tables/work_precision_summary.csv",
        "What an error costs: the cheapest time per period within an error of 1e-6 and 1e-9",
        "accuracy",
        "Work-precision summary",
        "work_precision_summary.rst",
        md="results/tables/work_precision_summary.md",
    )

if "profile" in config["bench"]:
    publish_table(
        "step_profile",
        "results/tables/step_profile.csv",
        "Where an implicit step's time goes: each kernel alone against one period",
        "accuracy",
        "Step profile",
        "step_profile.rst",
        md="results/tables/step_profile.md",
    )


# The phase grid (fig. 2A), its tolerance study and fig. 4's runs.


def phase_run_params(wildcards):
    """The scene of one phase-grid run (filsim.dynamics.phase_grid.phase_run_scene)."""
    from filsim.dynamics.phase_grid import phase_run_scene

    scene = phase_run_scene(
        config["scene"],
        PHASE_GRID,
        wildcards.variant,
        mubar=config_value(MUBAR_OF, wildcards.mubar, "mubar"),
        sigma=config_value(SIGMA_OF, wildcards.sigma, "sigma"),
    )
    return canonical(scene.to_dict())


def phase_label_input(wildcards):
    """Every run of the point: the base run and each variant's."""
    return [
        f"results/phase_grid/runs/{run}/sigma{wildcards.sigma}/mubar{wildcards.mubar}.nc"
        for run in PHASE_RUNS
    ]


def phase_label_sources():
    """(label, run, periods judged) of every label (filsim.dynamics.phase_grid.label_source)."""
    from filsim.dynamics.phase_grid import label_source

    return [[name, *label_source(PHASE_GRID, name)] for name in PHASE_LABELS]


def tolerance_run_params(wildcards):
    from filsim.dynamics.phase_grid import base_scene

    tol = TOL_OF[wildcards.tol]
    scene = base_scene(config["scene"], PHASE_GRID).at_point(
        config_value(MUBAR_OF, wildcards.mubar, "mubar"),
        config_value(SIGMA_OF, wildcards.sigma, "sigma"),
        PHASE_GRID["periods"],
    )
    return canonical(
        scene.replace({"integrator.rtol": tol, "integrator.atol": tol}).to_dict()
    )


def theta_run_params(wildcards):
    """A fig.-4 run: the base scene with phase_grid's integrator, phase_grid.periods long."""
    from filsim.dynamics.phase_grid import base_scene

    scene = base_scene(config["scene"], PHASE_GRID).at_point(
        config_value(MUBAR_OF, wildcards.mubar, "mubar"),
        config_value(SIGMA_OF, wildcards.sigma, "sigma"),
        PHASE_GRID["periods"],
    )
    return canonical(scene.to_dict())


# Short runs several to a job (config `batching`): every job is a process that pays
# about 1.6 s of start-up (imports, numba's first call) before its first step, as much
# as a fig.-4 run's first 130 periods. The rules phase_run, theta_run and phase_label
# stay for one file asked for by its name; where a batch makes the file too, Snakemake
# prefers the batch (a rule without wildcards).
BATCHING = config["batching"]


def batches(points, *, bin_decades, kind):
    """Jobs of several points each (filsim.workflow.run_batches): ``points`` are dicts
    with ``group`` (their files' folder below rule ``kind``'s), ``mubar`` (its file-name
    label) and more; each job is a dict with its ``points`` and its own ``log`` and
    ``benchmark`` paths."""
    jobs = []
    for members in run_batches(
        [(point["group"], MUBAR_OF[point["mubar"]], point) for point in points],
        bin_decades=bin_decades,
        runs_per_job=BATCHING["runs_per_job"],
    ):
        first, last = members[0], members[-1]
        stem = f"{first['group']}/batch_mubar{first['mubar']}_to_{last['mubar']}"
        jobs.append(
            {
                "points": members,
                "log": f"results/logs/{kind}/{stem}.log",
                "benchmark": f"results/benchmarks/{kind}/{stem}.tsv",
            }
        )
    return jobs


def _scenes_of(points, scene_of):
    return lambda wildcards: [
        scene_of(SimpleNamespace(**point["wildcards"])) for point in points
    ]


def run_jobs(points, scene_of, *, bin_decades, kind, folder):
    """Batches of simulation runs, the files of the rules named ``kind`` under
    ``results/{folder}``. Per job its run files, run logs, log, benchmark and scenes
    (``scene_of`` per run)."""
    return [
        {
            "outputs": [
                f"results/{folder}/{p['group']}/mubar{p['mubar']}.nc"
                for p in job["points"]
            ],
            "run_logs": [
                f"results/logs/{kind}/{p['group']}/mubar{p['mubar']}.log"
                for p in job["points"]
            ],
            "log": job["log"],
            "benchmark": job["benchmark"],
            "scenes": _scenes_of(job["points"], scene_of),
        }
        for job in batches(points, bin_decades=bin_decades, kind=kind)
    ]


PHASE_RUN_JOBS = run_jobs(
    [
        {
            "group": f"{variant}/sigma{sigma}",
            "mubar": mubar,
            "wildcards": {"variant": variant, "sigma": sigma, "mubar": mubar},
        }
        for variant in PHASE_RUNS
        for sigma in PHASE_SIGMAS
        for mubar in PHASE_MUBARS
    ],
    phase_run_params,
    bin_decades=BATCHING["phase_grid_bin_decades"],
    kind="phase_run",
    folder="phase_grid/runs",
)
THETA_RUN_JOBS = run_jobs(
    [
        {
            "group": f"sigma{BIFURCATION_SIGMA}",
            "mubar": mubar,
            "wildcards": {"sigma": BIFURCATION_SIGMA, "mubar": mubar},
        }
        for mubar in dict.fromkeys(BIFURCATION_MUBARS + ZOOM_MUBARS)
    ],
    theta_run_params,
    bin_decades=BATCHING["bifurcation_bin_decades"],
    kind="theta_run",
    folder="theta/runs",
)
# the grid's labellings, several points to a job in the runs' bins: each job's run files
# (PHASE_RUNS per point, point by point), labels, base labels and logs
PHASE_LABEL_JOBS = [
    {
        "inputs": [
            f"results/phase_grid/runs/{run}/{p['group']}/mubar{p['mubar']}.nc"
            for p in job["points"]
            for run in PHASE_RUNS
        ],
        "labels": [
            f"results/phase_grid/labels/{p['group']}/mubar{p['mubar']}.nc"
            for p in job["points"]
        ],
        "bases": [
            f"results/phases/{p['group']}/mubar{p['mubar']}.nc" for p in job["points"]
        ],
        "log": job["log"],
        "point_logs": [
            f"results/logs/phase_label/{p['group']}/mubar{p['mubar']}.log"
            for p in job["points"]
        ],
    }
    for job in batches(
        [
            {"group": f"sigma{s}", "mubar": m}
            for s in PHASE_SIGMAS
            for m in PHASE_MUBARS
        ],
        bin_decades=BATCHING["phase_grid_bin_decades"],
        kind="phase_label",
    )
]
