"""Snakemake adapter: labels and orbit Theta between each tolerance and the next."""

from filsim.dynamics.tolerance import tolerance_to_files
from filsim.workflow import logged


def main(inputs, params, output, log):
    with logged(log, output):
        tolerance_to_files(
            list(inputs),
            params.transient,
            params.theta_target,
            output=output.nc,
            csv_path=output.csv,
            md_path=output.md,
            phases=params.phases,
        )


main(snakemake.input, snakemake.params, snakemake.output, snakemake.log[0])
