"""Snakemake adapter: Theta_{n+1} against Theta_n at complex points of the fig.-4 scan."""

from filsim.io import read_dataset
from filsim.report.figures import save_figure, theta_return_map_figure
from filsim.workflow import logged


def main(inputs, params, output, log):
    with logged(log, output):
        fig = theta_return_map_figure(read_dataset(inputs[0]), count=params.return_maps)
        save_figure(fig, output.png, output.pdf)


main(snakemake.input, snakemake.params, snakemake.output, snakemake.log[0])
