"""Snakemake adapter: figs. 5A,B (tracers), 5C (MSD), the displacement CCDFs and the
filament's state over the tracer window."""

from filsim.io import read_dataset
from filsim.report.figures import (
    cpdf_figure,
    msd_figure,
    save_figure,
    tracer_snapshot_figure,
    window_state_figure,
)
from filsim.workflow import logged


def main(inputs, params, output, log):
    with logged(log, output):
        ds = read_dataset(inputs[0])
        fig = tracer_snapshot_figure(ds, snapshots=params.snapshots)
        save_figure(fig, output.tracers_png, output.tracers_pdf)
        save_figure(msd_figure(ds), output.msd_png, output.msd_pdf)
        save_figure(cpdf_figure(ds), output.cpdf_png, output.cpdf_pdf)
        save_figure(window_state_figure(ds), output.state_png, output.state_pdf)


main(snakemake.input, snakemake.params, snakemake.output, snakemake.log[0])
