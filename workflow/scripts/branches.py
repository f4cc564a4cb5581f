"""Snakemake adapter: a sigma column's period-1 orbits followed up its mubar rows."""

from filsim.orbits.grid_branches import branches_to_file
from filsim.workflow import logged


def main(inputs, params, output, log):
    with logged(log, output):
        ds = branches_to_file(
            list(inputs), params.branches, output[0], progress=lambda line: print(line, flush=True)
        )
        print(f"{ds.sizes['branch']} branches, {ds.sizes['bifurcation']} bifurcations")


main(snakemake.input, snakemake.params, snakemake.output, snakemake.log[0])
