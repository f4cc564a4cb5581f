# The mixing study (paper III.C, fig. 5): the advection (spin-up, tracers, the filament's
# tangent), then its statistics, figures and summary table; and what the advection costs.
from filsim.mixing import mixing_scene
from filsim.mixing.bench import bench_spec
from filsim.mixing.study import analysis_spec, run_spec
from filsim.workflow import canonical

# One study per point: the config's own (rules tracers, tracers_statistics, ...; files
# without a suffix) and each of tracers.points (rules tracers_1, tracers_statistics_1,
# ...; files named after the point, filsim.mixing.study.mixing_points).
for _index, _study in enumerate(MIXING_POINTS):
    _rule = "" if _index == 0 else f"_{_index}"
    _run = f"results/tracers/{_study['dir']}mixing_run.nc"
    _mixing = f"results/tracers/{_study['dir']}mixing.nc"
    _suffix = _study["suffix"]

    rule:
        name:
            f"tracers{_rule}"
        input:
            # the run file the spin-up starts from, if the config names one
            initial=_study["spec"]["initial"] or [],
        output:
            _run,
        log:
            f"results/logs/tracers/{_study['dir']}mixing_run.log",
        benchmark:
            f"results/benchmarks/tracers/{_study['dir']}mixing_run.tsv"
        conda:
            "../envs/filsim.yaml"
        # two threads share the tracers of each velocity evaluation (numba prange); a
        # checkpoint every 32 periods lets an interrupted run go on (--rerun-incomplete)
        threads: 2
        resources:
            mem_mb=3000,
            runtime=240,
        params:
            spec=canonical(run_spec(_study["spec"])),
            scene=canonical(mixing_scene(config["scene"], _study["spec"])),
            checkpoint=f"results/tracers/{_study['dir']}mixing_run.checkpoint.nc",
        script:
            "../scripts/tracers.py"

    rule:
        name:
            f"tracers_statistics{_rule}"
        input:
            _run,
        output:
            _mixing,
        log:
            f"results/logs/tracers/{_study['dir']}mixing.log",
        conda:
            "../envs/filsim.yaml"
        threads: 1
        resources:
            mem_mb=4000,
            runtime=60,
        params:
            spec=canonical(analysis_spec(_study["spec"])),
        script:
            "../scripts/tracers_statistics.py"

    rule:
        name:
            f"tracers_figure{_rule}"
        input:
            _mixing,
        output:
            **{
                f"{key}_{ext}": f"results/figures/{name}{_suffix}.{ext}"
                for key, name in MIXING_FIGURES.items()
                for ext in ("png", "pdf")
            },
        log:
            f"results/logs/tracers_figure{_suffix}.log",
        conda:
            "../envs/filsim.yaml"
        threads: 1
        resources:
            mem_mb=2000,
            runtime=10,
        params:
            snapshots=_study["spec"]["snapshot_periods"],
        script:
            "../scripts/tracers_figure.py"

    rule:
        name:
            f"tracers_summary{_rule}"
        input:
            _mixing,
        output:
            csv=f"results/tables/mixing_summary{_suffix}.csv",
            md=f"results/tables/mixing_summary{_suffix}.md",
        log:
            f"results/logs/tracers_summary{_suffix}.log",
        conda:
            "../envs/filsim.yaml"
        threads: 1
        resources:
            mem_mb=2000,
            runtime=5,
        script:
            "../scripts/tracers_summary.py"


rule tracers_bench:
    output:
        nc="results/bench/tracers.nc",
        csv="results/bench/tracers.csv",
    log:
        "results/logs/bench/tracers.log",
    benchmark:
        "results/benchmarks/bench/tracers.tsv"
    conda:
        "../envs/filsim.yaml"
    threads: 2
    resources:
        mem_mb=2000,
        runtime=60,
    params:
        spec=canonical(bench_spec(config["tracers"])),
        scene=canonical(mixing_scene(config["scene"], config["tracers"])),
    script:
        "../scripts/tracers_bench.py"


rule tracers_bench_figure:
    input:
        "results/bench/tracers.nc",
    output:
        png="results/figures/tracers_bench.png",
        pdf="results/figures/tracers_bench.pdf",
    log:
        "results/logs/tracers_bench_figure.log",
    conda:
        "../envs/filsim.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    script:
        "../scripts/tracers_bench_figure.py"
