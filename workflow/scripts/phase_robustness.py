"""Snakemake adapter: gather the phase labels, their consensus and the tables."""

from filsim.dynamics.robustness import robustness_to_files
from filsim.workflow import logged


def main(inputs, params, output, log):
    with logged(log, output):
        robustness_to_files(
            list(inputs),
            params.variants,
            output=output.nc,
            robustness_csv=output.robustness_csv,
            robustness_md=output.robustness_md,
            buckling_csv=output.buckling_csv,
            buckling_md=output.buckling_md,
        )


main(snakemake.input, snakemake.params, snakemake.output, snakemake.log[0])
