"""Snakemake adapter: figure of one benchmark study."""

from filsim.io import read_dataset
from filsim.report.figures import (
    profile_figure,
    save_figure,
    spatial_figure,
    stiffness_figure,
    work_precision_figure,
)
from filsim.workflow import logged

FIGURES = {
    "work_precision": work_precision_figure,
    "spatial": spatial_figure,
    "stiffness": stiffness_figure,
    "profile": profile_figure,
}


def main(inputs, params, output, log):
    with logged(log, output):
        fig = FIGURES[params.study](read_dataset(inputs[0]))
        save_figure(fig, output.png, output.pdf)


main(snakemake.input, snakemake.params, snakemake.output, snakemake.log[0])
