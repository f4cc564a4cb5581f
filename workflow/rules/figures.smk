# Figures read NetCDF and write PNG and PDF; nothing is computed here.


rule shapes_figure:
    input:
        "results/runs/sigma{sigma}/mubar{mubar}.nc",
    output:
        png="results/figures/shapes/sigma{sigma}/mubar{mubar}.png",
        pdf="results/figures/shapes/sigma{sigma}/mubar{mubar}.pdf",
    log:
        "results/logs/shapes_figure/sigma{sigma}/mubar{mubar}.log",
    conda:
        "../envs/filsim.yaml"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    params:
        max_shapes=config["figures"]["max_shapes"],
    script:
        "../scripts/shapes_figure.py"
