"""Snakemake adapter: the mixing study's statistics (params.spec) from input[0] into output[0]."""

from filsim.io import read_dataset, write_dataset
from filsim.mixing.study import analyse_mixing
from filsim.workflow import logged


def main(inputs, params, output, log):
    with logged(log, output):
        say = lambda msg: print(msg, flush=True)  # noqa: E731
        ds = analyse_mixing(read_dataset(inputs[0]), params.spec, progress=say)
        write_dataset(ds, output[0])


main(snakemake.input, snakemake.params, snakemake.output, snakemake.log[0])
