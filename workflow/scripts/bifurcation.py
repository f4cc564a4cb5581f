"""Snakemake adapter: Theta after the transient per mubar with each run's phase (fig. 4
data), and its tables: the attractors found (rule bifurcation) or the window's edges
(rule bifurcation_zoom, params.window)."""

from filsim.dynamics.bifurcation import bifurcation_to_file, summary_to_files, window_to_files
from filsim.workflow import logged


def main(inputs, params, output, log):
    with logged(log, output):
        ds = bifurcation_to_file(
            list(inputs), params.transient, output.nc, phases=params.phases, keep=params.keep
        )
        window = getattr(params, "window", None)
        if window:
            edges = window_to_files(ds, window["period"], window["near"], output.csv, output.md)
            print(f"window: {edges}")
        else:
            summary_to_files(ds, output.csv, output.md)


main(snakemake.input, snakemake.params, snakemake.output, snakemake.log[0])
