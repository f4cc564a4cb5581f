"""Snakemake adapter: the phase labels of several points in one process, point k's runs
(params.runs, in that order) at input[k * len(runs):], into output.labels[k] and
output.base[k] with its own log (log.points[k])."""

import sys

from filsim.dynamics.phase_grid import label_point_to_files
from filsim.workflow import logged


def main(inputs, params, output, log):
    n_runs = len(params.runs)
    points = list(zip(output.labels, output.base, log.points, strict=True))
    with logged(log.batch, output):
        for k, (labels, base, point_log) in enumerate(points):
            with logged(point_log, [labels, base]):
                run_paths = inputs[k * n_runs : (k + 1) * n_runs]
                label_point_to_files(
                    run_paths, params.runs, params.sources, params.phases, labels, base
                )
            print(f"point {k + 1}/{len(points)}: {labels}", file=sys.stderr)


main(snakemake.input, snakemake.params, snakemake.output, snakemake.log)
