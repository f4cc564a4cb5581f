"""Snakemake adapter: fig. 4, the dense scan with the phase grid along its axis and the
zoom with the window's edges."""

from filsim.dynamics.bifurcation import FAMILY_GAP, window_edges
from filsim.io import read_dataset
from filsim.report.figures import bifurcation_figure, save_figure
from filsim.workflow import logged


def main(inputs, params, output, log):
    with logged(log, output):
        theta, zoom = read_dataset(inputs.theta), read_dataset(inputs.zoom)
        window = window_edges(
            zoom["mubar"].values,
            zoom["attractor_period"].values,
            params.window["period"],
            params.window["near"],
            multiples=True,
            max_gap=FAMILY_GAP,
        )
        phases = read_dataset(inputs.phases)
        fig = bifurcation_figure(theta, zoom=zoom, phases=phases, window=window)
        save_figure(fig, output.png, output.pdf)


main(snakemake.input, snakemake.params, snakemake.output, snakemake.log[0])
