"""Snakemake adapter: the branch diagram of a sigma column, over fig. 4's Theta if given."""

from filsim.io import read_dataset
from filsim.report.figures import branch_figure, save_figure
from filsim.workflow import logged


def main(inputs, output, log):
    with logged(log, output):
        theta = read_dataset(inputs.theta[0]) if len(inputs.theta) else None
        save_figure(branch_figure(read_dataset(inputs.branches), theta), output.png, output.pdf)


main(snakemake.input, snakemake.output, snakemake.log[0])
