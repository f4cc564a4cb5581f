"""Snakemake adapter: what an error costs, per work-precision case and method, as CSV and
Markdown."""

from filsim.report.tables import write_work_precision_table
from filsim.workflow import logged


def main(inputs, output, log):
    with logged(log, output):
        rows = write_work_precision_table(inputs[0], output.csv, output.md)
        print(f"{len(rows)} rows")


main(snakemake.input, snakemake.output, snakemake.log[0])
