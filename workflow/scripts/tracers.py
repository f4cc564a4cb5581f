"""Snakemake adapter: the mixing study's advection (params.spec, params.scene) into output[0]."""

import os

# threads that wait passively: on a shared machine spinning ones take the cores from the
# threads that work (measured: 2.6x slower velocity evaluations with spinning threads)
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import sys  # noqa: E402

from filsim.io import write_dataset, write_partial  # noqa: E402
from filsim.mixing.study import MixingError, run_tracers  # noqa: E402
from filsim.workflow import logged  # noqa: E402


def main(params, output, log, threads):
    with logged(log, output):
        say = lambda msg: print(msg, flush=True)  # noqa: E731
        try:
            ds = run_tracers(
                params.scene, params.spec, progress=say, threads=threads,
                checkpoint=params.checkpoint,
            )  # fmt: skip
        except MixingError as err:
            failed = write_partial(err.dataset, output[0])
            print(f"{err}; partial run in {failed}", file=sys.stderr)
            raise
        write_dataset(ds, output[0])


main(snakemake.params, snakemake.output, snakemake.log[0], snakemake.threads)
