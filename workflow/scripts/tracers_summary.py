"""Snakemake adapter: the mixing summary (CSV and Markdown) from the study in input[0]."""

from filsim.io import read_dataset
from filsim.mixing.summary import write_summary
from filsim.workflow import logged


def main(inputs, output, log):
    with logged(log, output):
        write_summary(read_dataset(inputs[0]), output.csv, output.md, source=inputs[0])


main(snakemake.input, snakemake.output, snakemake.log[0])
