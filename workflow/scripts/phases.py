"""Snakemake adapter: the phase labels of one point's runs, stacked along `variant`."""

from filsim.dynamics.phase_files import classify_point_to_file
from filsim.dynamics.phase_grid import BASE
from filsim.workflow import logged


def main(inputs, params, output, log):
    with logged(log, output):
        path_of = dict(zip(params.runs, inputs, strict=True))
        sources = [(name, path_of[run], periods) for name, run, periods in params.sources]
        classify_point_to_file(
            sources, params.phases, output.labels, lyapunov_for=(BASE,), base_output=output.base
        )


main(snakemake.input, snakemake.params, snakemake.output, snakemake.log[0])
