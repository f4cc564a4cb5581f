"""Snakemake adapter: what the tracer advection costs (params.spec, params.scene)."""

import os

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")  # as in tracers.py

from filsim.io import write_dataset  # noqa: E402
from filsim.mixing.bench import run_bench, write_bench_csv  # noqa: E402
from filsim.workflow import logged  # noqa: E402


def main(params, output, log):
    with logged(log, output):
        say = lambda msg: print(msg, flush=True)  # noqa: E731
        ds = run_bench(params.scene, params.spec, progress=say)
        write_dataset(ds, output.nc)
        write_bench_csv(ds, output.csv)


main(snakemake.params, snakemake.output, snakemake.log[0])
