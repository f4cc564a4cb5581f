"""Snakemake adapter: table II from the per-point cycle files, its comparison with the paper
and every entry classified."""

from filsim.report.table2_entries import write_table2_entries
from filsim.report.tables import write_table2, write_table2_comparison
from filsim.workflow import logged


def main(inputs, params, output, log):
    with logged(log, output):
        cycles = list(inputs.cycles)
        write_table2(cycles, output.csv, output.tex)
        rows = write_table2_comparison(cycles, output.comparison, int(params.p_max))
        for row in rows:
            print(row)
        write_table2_entries(
            cycles,
            output.entries,
            output.entries_tex,
            output.entry_classes,
            int(params.p_max),
            straight_files=list(inputs.straight),
        )


main(snakemake.input, snakemake.params, snakemake.output, snakemake.log[0])
