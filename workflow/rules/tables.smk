# Tables of the paper generated from the config and results.


rule table1:
    output:
        csv="results/tables/table1_parameters.csv",
        tex="results/tables/table1_parameters.tex",
    log:
        "results/logs/table1.log",
    conda:
        "../envs/filsim.yaml"
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    params:
        scene=canonical(config["scene"]),
        mubar=config["grid"]["mubar"],
        sigma=config["grid"]["sigma"],
    script:
        "../scripts/table1.py"
