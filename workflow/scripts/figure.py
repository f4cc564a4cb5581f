"""Snakemake adapter: one figure from one NetCDF input (params.figure names it)."""

from filsim.io import read_dataset
from filsim.report.figures import (
    drag_comparison_figure,
    leading_period_figure,
    orbit_figure,
    phase_diagram_figure,
    save_figure,
    setup_sketch_figure,
    table2_classes_figure,
    theta_map_figure,
)
from filsim.workflow import logged

FIGURES = {
    "phase_diagram": phase_diagram_figure,
    "setup": setup_sketch_figure,
    "drag_comparison": drag_comparison_figure,
}

# figures drawn from a CSV table, not a NetCDF dataset
CSV_FIGURES = {
    "leading_period": leading_period_figure,
    "table2_classes": table2_classes_figure,
}


def main(inputs, params, output, log):
    with logged(log, output):
        if params.figure in CSV_FIGURES:
            save_figure(CSV_FIGURES[params.figure](inputs[0]), output.png, output.pdf)
            return
        ds = read_dataset(inputs[0])
        if params.figure == "orbit":
            fig = orbit_figure(ds)
        elif params.figure == "theta_map":
            fig = theta_map_figure(ds, transient=params.transient)
        else:
            fig = FIGURES[params.figure](ds)
        save_figure(fig, output.png, output.pdf)


main(snakemake.input, snakemake.params, snakemake.output, snakemake.log[0])
