# One long stroboscopic run per (mubar, sigma) grid point.


rule simulate:
    output:
        "results/runs/sigma{sigma}/mubar{mubar}.nc",
    log:
        "results/logs/simulate/sigma{sigma}/mubar{mubar}.log",
    benchmark:
        "results/benchmarks/simulate/sigma{sigma}/mubar{mubar}.tsv"
    conda:
        "../envs/filsim.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=360,
    params:
        scene=run_scene,
    script:
        "../scripts/simulate.py"
