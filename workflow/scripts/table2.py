"""Snakemake adapter: table II from the per-point cycle files."""

from filsim.pipeline import logged
from filsim.tables import write_table2


def main(inputs, output, log):
    with logged(log):
        write_table2(list(inputs), output.csv, output.tex)


main(snakemake.input, snakemake.output, snakemake.log[0])
