"""Snakemake adapter: the branches of every sigma column, one row per branch."""

from filsim.report.tables import write_branch_summary
from filsim.workflow import logged


def main(inputs, output, log):
    with logged(log, output):
        rows = write_branch_summary(list(inputs), output[0])
        print(f"{len(rows)} rows")


main(snakemake.input, snakemake.output, snakemake.log[0])
