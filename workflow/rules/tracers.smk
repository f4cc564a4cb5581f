# The mixing study (paper III.C, fig. 5): the advection (spin-up, tracers, the filament's
# tangent), then its statistics, figures and summary table; and what the advection costs.
from filsim.mixing import mixing_scene
from filsim.mixing.bench import bench_spec
from filsim.mixing.study import analysis_spec, run_spec
from filsim.workflow import canonical


rule tracers:
    input:
        # the run file the spin-up starts from, if the config names one
        initial=lambda wc: config["tracers"]["initial"] or [],
    output:
        "results/tracers/mixing_run.nc",
    log:
        "results/logs/tracers/mixing_run.log",
    benchmark:
        "results/benchmarks/tracers/mixing_run.tsv"
    conda:
        "../envs/filsim.yaml"
    # two threads share the tracers of each velocity evaluation (numba prange); a
    # checkpoint every 32 periods lets an interrupted run go on (--rerun-incomplete)
    threads: 2
    resources:
        mem_mb=3000,
        runtime=240,
    params:
        spec=canonical(run_spec(config["tracers"])),
        scene=canonical(mixing_scene(config["scene"], config["tracers"])),
        checkpoint="results/tracers/mixing_run.checkpoint.nc",
    script:
        "../scripts/tracers.py"


rule tracers_statistics:
    input:
        "results/tracers/mixing_run.nc",
    output:
        "results/tracers/mixing.nc",
    log:
        "results/logs/tracers/mixing.log",
    conda:
        "../envs/filsim.yaml"
    threads: 1
    resources:
        mem_mb=4000,
        runtime=60,
    params:
        spec=canonical(analysis_spec(config["tracers"])),
    script:
        "../scripts/tracers_statistics.py"


rule tracers_figure:
    input:
        "results/tracers/mixing.nc",
    output:
        tracers_png="results/figures/fig5ab_tracers.png",
        tracers_pdf="results/figures/fig5ab_tracers.pdf",
        msd_png="results/figures/fig5c_msd.png",
        msd_pdf="results/figures/fig5c_msd.pdf",
        cpdf_png="results/figures/fig5_cpdf.png",
        cpdf_pdf="results/figures/fig5_cpdf.pdf",
        state_png="results/figures/fig5_window_state.png",
        state_pdf="results/figures/fig5_window_state.pdf",
    log:
        "results/logs/tracers_figure.log",
    conda:
        "../envs/filsim.yaml"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    params:
        snapshots=config["tracers"]["snapshot_periods"],
    script:
        "../scripts/tracers_figure.py"


rule tracers_summary:
    input:
        "results/tracers/mixing.nc",
    output:
        csv="results/tables/mixing_summary.csv",
        md="results/tables/mixing_summary.md",
    log:
        "results/logs/tracers_summary.log",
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
