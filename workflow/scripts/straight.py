"""Snakemake adapter: the straight fixed point of one grid cell and its multipliers."""

from filsim.orbits.straight import straight_to_file
from filsim.workflow import logged


def main(inputs, params, output, log):
    with logged(log, output):
        ds = straight_to_file(
            inputs[0], params.straight, output[0], progress=lambda line: print(line, flush=True)
        )
        print(
            f"stable at {ds.attrs['straight.n_stable']}, unstable at "
            f"{ds.attrs['straight.n_unstable']}, not held at {ds.attrs['straight.n_not_held']} "
            f"of {ds.attrs['straight.n_orientations']} orientations"
        )


main(snakemake.input, snakemake.params, snakemake.output, snakemake.log[0])
