"""Snakemake adapter: the tracer advection's cost figure from input[0]."""

from filsim.io import read_dataset
from filsim.report.figures import save_figure, tracer_bench_figure
from filsim.workflow import logged


def main(inputs, output, log):
    with logged(log, output):
        save_figure(tracer_bench_figure(read_dataset(inputs[0])), output.png, output.pdf)


main(snakemake.input, snakemake.output, snakemake.log[0])
