# Fig. 2A over table I's ranges: every grid point run several times with what
# should not matter changed, each run labelled, the labels gathered with their
# consensus and tables; and the tolerance study behind the runs' tolerance.


rule phase_run:
    output:
        "results/phase_grid/runs/{variant}/sigma{sigma}/mubar{mubar}.nc",
    log:
        "results/logs/phase_run/{variant}/sigma{sigma}/mubar{mubar}.log",
    benchmark:
        "results/benchmarks/phase_run/{variant}/sigma{sigma}/mubar{mubar}.tsv"
    conda:
        "../envs/filsim.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=120,
    params:
        scene=phase_run_params,
    script:
        "../scripts/simulate.py"


# the grid's runs, several to a job (common.smk, batching)
for _index, _job in enumerate(PHASE_RUN_JOBS):

    rule:
        name:
            f"phase_runs_{_index}"
        output:
            _job["outputs"],
        log:
            batch=_job["log"],
            runs=_job["run_logs"],
        benchmark:
            _job["benchmark"]
        conda:
            "../envs/filsim.yaml"
        threads: 1
        resources:
            mem_mb=1000,
            runtime=120,
        params:
            scenes=_job["scenes"],
        script:
            "../scripts/simulate_batch.py"


# what a point's labelling reads besides its runs, the same for one point (rule
# phase_label) and for several (rules phase_labels_*)
PHASE_LABEL_PARAMS = dict(
    phases=canonical(
        config["phases"] | {"lyapunov_periods": PHASE_GRID["lyapunov_periods"]}
    ),
    sources=phase_label_sources(),
    runs=PHASE_RUNS,
)


rule phase_label:
    input:
        phase_label_input,
    output:
        labels="results/phase_grid/labels/sigma{sigma}/mubar{mubar}.nc",
        base="results/phases/sigma{sigma}/mubar{mubar}.nc",
    log:
        "results/logs/phase_label/sigma{sigma}/mubar{mubar}.log",
    conda:
        "../envs/filsim.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=30,
    params:
        **PHASE_LABEL_PARAMS,
    script:
        "../scripts/phases.py"


# the grid's labellings, several points to a job (common.smk, batching); rule
# phase_label stays for a point no batch holds
for _index, _job in enumerate(PHASE_LABEL_JOBS):

    rule:
        name:
            f"phase_labels_{_index}"
        input:
            _job["inputs"],
        output:
            labels=_job["labels"],
            base=_job["bases"],
        log:
            batch=_job["log"],
            points=_job["point_logs"],
        conda:
            "../envs/filsim.yaml"
        threads: 1
        resources:
            mem_mb=1000,
            runtime=30,
        params:
            **PHASE_LABEL_PARAMS,
        script:
            "../scripts/phases_batch.py"


rule phase_robustness:
    input:
        expand(
            "results/phase_grid/labels/sigma{sigma}/mubar{mubar}.nc",
            sigma=PHASE_SIGMAS,
            mubar=PHASE_MUBARS,
        ),
    output:
        nc="results/phases.nc",
        robustness_csv="results/tables/phase_robustness.csv",
        robustness_md="results/tables/phase_robustness.md",
        buckling_csv="results/tables/phase_buckling.csv",
        buckling_md="results/tables/phase_buckling.md",
    log:
        "results/logs/phase_robustness.log",
    conda:
        "../envs/filsim.yaml"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    params:
        variants=PHASE_LABELS,
    script:
        "../scripts/phase_robustness.py"


rule phase_diagram_figure:
    input:
        "results/phases.nc",
    output:
        png="results/figures/fig2a_phase_diagram.png",
        pdf="results/figures/fig2a_phase_diagram.pdf",
    log:
        "results/logs/phase_diagram_figure.log",
    conda:
        "../envs/filsim.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    params:
        figure="phase_diagram",
    script:
        "../scripts/figure.py"


rule tolerance_run:
    output:
        "results/phase_grid/tolerance/tol{tol}/sigma{sigma}/mubar{mubar}.nc",
    log:
        "results/logs/tolerance_run/tol{tol}/sigma{sigma}/mubar{mubar}.log",
    benchmark:
        "results/benchmarks/tolerance_run/tol{tol}/sigma{sigma}/mubar{mubar}.tsv"
    conda:
        "../envs/filsim.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=120,
    params:
        scene=tolerance_run_params,
    script:
        "../scripts/simulate.py"


rule tolerance_study:
    input:
        [
            f"results/phase_grid/tolerance/tol{tol}/sigma{sigma}/mubar{mubar}.nc"
            for tol in TOL_OF
            for sigma, mubar in TOLERANCE_POINTS
        ],
    output:
        nc="results/phase_grid/tolerance.nc",
        csv="results/tables/phase_tolerance.csv",
        md="results/tables/phase_tolerance.md",
    log:
        "results/logs/tolerance_study.log",
    conda:
        "../envs/filsim.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    params:
        transient=config["phases"]["transient"],
        theta_target=TOLERANCE_STUDY["theta_target"],
        phases=canonical(config["phases"]),
    script:
        "../scripts/tolerance_study.py"
