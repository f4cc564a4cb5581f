"""Snakemake adapter: simulate several scenes (params.scenes) in one process, scene k
into output[k] with its own log (log.runs[k]); the job's log lists what each took."""

import sys
import time

from filsim.scene import Scene
from filsim.simulate import simulate_to_file
from filsim.workflow import logged


def main(params, output, log):
    with logged(log.batch, output):
        n_runs = len(output)
        for k, (scene, path, run_log) in enumerate(
            zip(params.scenes, output, log.runs, strict=True), 1
        ):
            start = time.perf_counter()
            with logged(run_log, [path]):
                # a checkpoint beside each output lets a rerun of a killed job resume
                # its unfinished run
                result = simulate_to_file(Scene.from_dict(scene), path, progress=True)
                print(f"wrote {path}: {result.counters} in {result.wall_time_s:.3g} s")
            print(
                f"run {k}/{n_runs}: {path}, {result.message}, "
                f"integration {result.wall_time_s:.3g} s of {time.perf_counter() - start:.3g} s",
                file=sys.stderr,
            )


main(snakemake.params, snakemake.output, snakemake.log)
