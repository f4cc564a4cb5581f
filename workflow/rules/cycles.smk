# Periodic orbits of the period map per grid point, table II, figs. 2B and 3A-B.


rule cycles:
    input:
        "results/runs/sigma{sigma}/mubar{mubar}.nc",
    output:
        "results/cycles/sigma{sigma}/mubar{mubar}.nc",
    log:
        "results/logs/cycles/sigma{sigma}/mubar{mubar}.log",
    benchmark:
        "results/benchmarks/cycles/sigma{sigma}/mubar{mubar}.tsv"
    conda:
        "../envs/filsim.yaml"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=600,
    params:
        cycles=lambda wc: cycles_params(config["cycles"], wc.sigma, wc.mubar),
    script:
        "../scripts/cycles.py"


# The straight fixed point of each cell (table II's period 1 counts it apart from
# buckled period-1 orbits).
rule straight:
    input:
        "results/runs/sigma{sigma}/mubar{mubar}.nc",
    output:
        "results/straight/sigma{sigma}/mubar{mubar}.nc",
    log:
        "results/logs/straight/sigma{sigma}/mubar{mubar}.log",
    benchmark:
        "results/benchmarks/straight/sigma{sigma}/mubar{mubar}.tsv"
    conda:
        "../envs/filsim.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=60,
    params:
        straight=canonical(config["cycles"].get("straight", {})),
    script:
        "../scripts/straight.py"


rule table2:
    input:
        cycles=expand(
            "results/cycles/sigma{sigma}/mubar{mubar}.nc", sigma=SIGMAS, mubar=MUBARS
        ),
        straight=expand(
            "results/straight/sigma{sigma}/mubar{mubar}.nc", sigma=SIGMAS, mubar=MUBARS
        ),
    output:
        csv="results/tables/table2_cycles.csv",
        tex="results/tables/table2_cycles.tex",
        comparison="results/tables/table2_vs_paper.csv",
        entries="results/tables/table2_entries.csv",
        entries_tex="results/tables/table2_entries.tex",
        entry_classes="results/tables/table2_entry_classes.csv",
    log:
        "results/logs/table2.log",
    conda:
        "../envs/filsim.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    params:
        p_max=config["cycles"]["search"]["p_max"],
    script:
        "../scripts/table2.py"


rule leading_period_figure:
    input:
        "results/tables/table2_entries.csv",
    output:
        png="results/figures/fig2b_leading_period.png",
        pdf="results/figures/fig2b_leading_period.pdf",
    log:
        "results/logs/leading_period_figure.log",
    conda:
        "../envs/filsim.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    params:
        figure="leading_period",
    script:
        "../scripts/figure.py"


rule table2_classes_figure:
    input:
        "results/tables/table2_entries.csv",
    output:
        png="results/figures/table2_classes.png",
        pdf="results/figures/table2_classes.pdf",
    log:
        "results/logs/table2_classes_figure.log",
    conda:
        "../envs/filsim.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    params:
        figure="table2_classes",
    script:
        "../scripts/figure.py"


rule orbit_figure:
    input:
        f"results/cycles/sigma{ORBIT_POINT[0]}/mubar{ORBIT_POINT[1]}.nc",
    output:
        png="results/figures/fig3ab_orbit.png",
        pdf="results/figures/fig3ab_orbit.pdf",
    log:
        "results/logs/orbit_figure.log",
    conda:
        "../envs/filsim.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    params:
        figure="orbit",
    script:
        "../scripts/figure.py"


# `filsim continue` in the workflow (beyond the paper): one orbit followed in mubar
# to where it ends, seeded from a run's recurrences (`cycles.continuation`).
if config["cycles"].get("continuation"):
    CONTINUATION_POINT = (
        grid_label(config["cycles"]["continuation"]["sigma"]),
        grid_label(config["cycles"]["continuation"]["mubar"]),
    )

    rule continuation:
        input:
            f"results/runs/sigma{CONTINUATION_POINT[0]}/mubar{CONTINUATION_POINT[1]}.nc",
        output:
            nc="results/continuation/continuation.nc",
            png="results/figures/continuation.png",
            pdf="results/figures/continuation.pdf",
        log:
            "results/logs/continuation.log",
        benchmark:
            "results/benchmarks/continuation.tsv"
        conda:
            "../envs/filsim.yaml"
        threads: 1
        resources:
            mem_mb=2000,
            runtime=120,
        params:
            continuation=canonical(
                {
                    k: v
                    for k, v in config["cycles"]["continuation"].items()
                    if k not in ("sigma", "mubar")
                }
            ),
        script:
            "../scripts/continuation.py"


# The period-1 orbits converged in a sigma column, followed along it by pseudo-arclength
# (`cycles.branches`; beyond the paper): the lowest row's up through the column, later
# rows' not on an earlier branch to their neighbouring rows; drawn over fig. 4's Theta
# where that figure's sigma is the column's.
if config["cycles"].get("branches"):

    rule branches:
        input:
            lambda wc: expand(
                "results/cycles/sigma{sigma}/mubar{mubar}.nc",
                sigma=wc.sigma,
                mubar=MUBARS,
            ),
        output:
            "results/branches/sigma{sigma}.nc",
        log:
            "results/logs/branches/sigma{sigma}.log",
        benchmark:
            "results/benchmarks/branches/sigma{sigma}.tsv"
        conda:
            "../envs/filsim.yaml"
        threads: 1
        resources:
            mem_mb=2000,
            runtime=600,
        params:
            branches=canonical(config["cycles"]["branches"]),
        script:
            "../scripts/branches.py"

    rule branch_summary:
        input:
            expand("results/branches/sigma{sigma}.nc", sigma=SIGMAS),
        output:
            "results/tables/branch_summary.csv",
        log:
            "results/logs/branch_summary.log",
        conda:
            "../envs/filsim.yaml"
        threads: 1
        resources:
            mem_mb=1000,
            runtime=10,
        script:
            "../scripts/branch_summary.py"

    publish_table(
        "branch_summary",
        "results/tables/branch_summary.csv",
        "Branches: the period-1 orbits of each column followed along it",
        "map",
        "Branches up the sigma columns",
        "branch_summary.rst",
    )

    rule branch_figure:
        input:
            branches="results/branches/sigma{sigma}.nc",
            theta=lambda wc: (
                [f"results/theta/sigma{BIFURCATION_SIGMA}.nc"]
                if wc.sigma == BIFURCATION_SIGMA
                else []
            ),
        output:
            png="results/figures/branches/sigma{sigma}.png",
            pdf="results/figures/branches/sigma{sigma}.pdf",
        log:
            "results/logs/branch_figure/sigma{sigma}.log",
        conda:
            "../envs/filsim.yaml"
        threads: 1
        resources:
            mem_mb=1000,
            runtime=10,
        script:
            "../scripts/branch_figure.py"
