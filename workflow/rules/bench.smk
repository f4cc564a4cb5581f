# What accuracy costs: one job per study, then its figure.


rule bench:
    output:
        "results/bench/{study}.nc",
    log:
        "results/logs/bench/{study}.log",
    benchmark:
        "results/benchmarks/bench/{study}.tsv"
    wildcard_constraints:
        study="work_precision|spatial|stiffness|profile",
    conda:
        "../envs/filsim.yaml"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=120,
    params:
        spec=lambda wc: canonical(config["bench"][wc.study]),
        scene=canonical(config["scene"]),
    script:
        "../scripts/bench.py"


rule bench_figure:
    input:
        "results/bench/{study}.nc",
    output:
        png="results/figures/bench/{study}.png",
        pdf="results/figures/bench/{study}.pdf",
    log:
        "results/logs/bench_figure/{study}.log",
    conda:
        "../envs/filsim.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    params:
        study="{study}",
    script:
        "../scripts/bench_figure.py"


rule profile_table:
    input:
        "results/bench/profile.nc",
    output:
        csv="results/tables/step_profile.csv",
        md="results/tables/step_profile.md",
    log:
        "results/logs/profile_table.log",
    conda:
        "../envs/filsim.yaml"
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    script:
        "../scripts/profile_table.py"


rule work_precision_table:
    input:
        "results/bench/work_precision.nc",
    output:
        csv="results/tables/work_precision_summary.csv",
        md="results/tables/work_precision_summary.md",
    log:
        "results/logs/work_precision_table.log",
    conda:
        "../envs/filsim.yaml"
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    script:
        "../scripts/work_precision_table.py"
