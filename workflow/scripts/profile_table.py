"""Snakemake adapter: the step profile as a CSV and Markdown table."""

from filsim.report.tables import write_profile_table
from filsim.workflow import logged


def main(inputs, output, log):
    with logged(log, output):
        rows = write_profile_table(inputs[0], output.csv, output.md)
        print(f"{len(rows)} rows")


main(snakemake.input, snakemake.output, snakemake.log[0])
