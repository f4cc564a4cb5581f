"""Snakemake adapter: the phase labels of one point's runs, stacked along `variant`."""

from filsim.dynamics.phase_grid import label_point_to_files
from filsim.workflow import logged


def main(inputs, params, output, log):
    with logged(log, output):
        label_point_to_files(
            inputs, params.runs, params.sources, params.phases, output.labels, output.base
        )


main(snakemake.input, snakemake.params, snakemake.output, snakemake.log[0])
