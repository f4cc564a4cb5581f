# The Theta map: fig. 3C at one point, the bifurcation diagram (fig. 4) over a
# dense mubar range and a zoom on a periodic window, and the return maps.


rule theta_map_figure:
    input:
        f"results/runs/sigma{THETA_POINT[0]}/mubar{THETA_POINT[1]}.nc",
    output:
        png="results/figures/fig3c_theta_map.png",
        pdf="results/figures/fig3c_theta_map.pdf",
    log:
        "results/logs/theta_map_figure.log",
    conda:
        "../envs/filsim.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    params:
        figure="theta_map",
        transient=config["phases"]["transient"],
    script:
        "../scripts/figure.py"


rule theta_run:
    output:
        "results/theta/runs/sigma{sigma}/mubar{mubar}.nc",
    log:
        "results/logs/theta_run/sigma{sigma}/mubar{mubar}.log",
    benchmark:
        "results/benchmarks/theta_run/sigma{sigma}/mubar{mubar}.tsv"
    conda:
        "../envs/filsim.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=120,
    params:
        scene=theta_run_params,
    script:
        "../scripts/simulate.py"


# fig. 4's runs, several to a job (common.smk, batching)
for _index, _job in enumerate(THETA_RUN_JOBS):

    rule:
        name:
            f"theta_runs_{_index}"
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


rule bifurcation:
    input:
        expand(
            "results/theta/runs/sigma{sigma}/mubar{mubar}.nc",
            sigma=BIFURCATION_SIGMA,
            mubar=BIFURCATION_MUBARS,
        ),
    output:
        nc=f"results/theta/sigma{BIFURCATION_SIGMA}.nc",
        csv="results/tables/bifurcation_periods.csv",
        md="results/tables/bifurcation_periods.md",
    log:
        "results/logs/bifurcation.log",
    conda:
        "../envs/filsim.yaml"
    threads: 1
    resources:
        mem_mb=4000,
        runtime=20,
    params:
        transient=config["phases"]["transient"],
        keep=config["bifurcation"]["keep"],
        phases=canonical(config["phases"]),
    script:
        "../scripts/bifurcation.py"


rule bifurcation_zoom:
    input:
        expand(
            "results/theta/runs/sigma{sigma}/mubar{mubar}.nc",
            sigma=BIFURCATION_SIGMA,
            mubar=ZOOM_MUBARS,
        ),
    output:
        nc=f"results/theta/sigma{BIFURCATION_SIGMA}_zoom.nc",
        csv="results/tables/bifurcation_window.csv",
        md="results/tables/bifurcation_window.md",
    log:
        "results/logs/bifurcation_zoom.log",
    conda:
        "../envs/filsim.yaml"
    threads: 1
    resources:
        mem_mb=4000,
        runtime=20,
    params:
        transient=config["phases"]["transient"],
        keep=config["bifurcation"]["keep"],
        phases=canonical(config["phases"]),
        window=canonical(config["bifurcation"]["window"]),
    script:
        "../scripts/bifurcation.py"


rule bifurcation_figure:
    input:
        theta=f"results/theta/sigma{BIFURCATION_SIGMA}.nc",
        zoom=f"results/theta/sigma{BIFURCATION_SIGMA}_zoom.nc",
        phases="results/phases.nc",
    output:
        png="results/figures/fig4_bifurcation.png",
        pdf="results/figures/fig4_bifurcation.pdf",
    log:
        "results/logs/bifurcation_figure.log",
    conda:
        "../envs/filsim.yaml"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    params:
        window=canonical(config["bifurcation"]["window"]),
    script:
        "../scripts/bifurcation_figure.py"


rule theta_return_map_figure:
    input:
        f"results/theta/sigma{BIFURCATION_SIGMA}.nc",
    output:
        png="results/figures/fig4_theta_return_maps.png",
        pdf="results/figures/fig4_theta_return_maps.pdf",
    log:
        "results/logs/theta_return_map_figure.log",
    conda:
        "../envs/filsim.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    params:
        return_maps=config["bifurcation"]["return_maps"],
    script:
        "../scripts/theta_return_map_figure.py"
