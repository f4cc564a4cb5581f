"""Glue between the Snakemake workflow and the package.

Workflow scripts stay thin: they call these functions with the ``params``
slice their rule declares, never the global config.
"""

from __future__ import annotations

import contextlib
import logging
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from .scene import Scene


def grid_label(value: float) -> str:
    """Canonical text of a grid value in file names (``3.35e5`` -> ``335000``)."""
    return f"{float(value):.6g}"


def point_scene(base: dict[str, Any] | None, *, mubar: float, sigma: float, periods: int) -> dict:
    """Scene dictionary of one grid point: ``base`` with the point and run length set.

    Returned as a plain dict so that Snakemake can compare it between runs
    (a changed value reruns exactly the jobs it reaches). Validated here so a
    bad base scene fails while the DAG is built, before any job runs.
    """
    overrides = {"filament.mubar": mubar, "flow.sigma": sigma, "record.periods": periods}
    scene = Scene.from_dict(base or {}).replace(overrides)
    return scene.to_dict()


@contextlib.contextmanager
def logged(path: str | Path) -> Iterator[None]:
    """Send stdout, stderr and the logging module to ``path`` for the block."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w") as stream:
        handler = logging.StreamHandler(stream)
        root = logging.getLogger()
        root.addHandler(handler)
        root.setLevel(logging.INFO)
        try:
            with contextlib.redirect_stdout(stream), contextlib.redirect_stderr(stream):
                yield
        finally:
            root.removeHandler(handler)


def simulate_scene_to_file(scene_dict: dict[str, Any], output: str | Path) -> None:
    """Simulate a scene given as a dict and write its run file (partial run on failure)."""
    from .io import run_to_dataset, write_dataset
    from .simulate import SimulationError, simulate

    scene = Scene.from_dict(scene_dict)
    try:
        result = simulate(scene, progress=True)
    except SimulationError as err:
        failed = Path(output).with_suffix(".failed.nc")
        write_dataset(run_to_dataset(err.result), failed)
        print(f"simulation failed: {err}; partial run in {failed}", file=sys.stderr)
        raise
    write_dataset(run_to_dataset(result), output)
    print(
        f"wrote {output}: {result.counters} in {result.wall_time_s:.3g} s",
        file=sys.stderr,
    )
