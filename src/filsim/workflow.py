"""Glue between the Snakemake workflow and the package, used by the workflow only.

The rules use these to turn the config into each job's ``params`` (file-name
labels of grid values, the scene of a grid point, a point's search settings)
and the scripts to send a job's output to its log. The science the scripts
call lives in the stages' own modules; the command line does not import this.
"""

from __future__ import annotations

import contextlib
import logging
import math
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from .scene import Scene, grid_label, number_text_hint

__all__ = [
    "ConfigError",
    "canonical",
    "check_config_scenes",
    "cycles_params",
    "describe_schema_error",
    "grid_label",
    "log_grid",
    "logged",
    "point_scene",
    "run_batches",
    "validate_config",
]


def canonical(value: Any) -> Any:
    """``value`` with every mapping's keys sorted, recursively.

    Snakemake reruns a job when its ``params`` compare unequal, and it
    compares mappings in order; sorting makes a reordered config rerun nothing.
    """
    if isinstance(value, dict):
        return {key: canonical(value[key]) for key in sorted(value)}
    if isinstance(value, list | tuple):
        return [canonical(v) for v in value]
    return value


def log_grid(start: float, stop: float, num: int) -> list[float]:
    """``num`` log-spaced values from ``start`` to ``stop``, rounded to 3 significant digits."""
    import numpy as np

    values = np.geomspace(float(start), float(stop), int(num))
    return [float(f"{v:.3g}") for v in values]


def point_scene(base: dict[str, Any] | None, *, mubar: float, sigma: float, periods: int) -> dict:
    """Scene dictionary of one grid point: ``base`` at the point, run ``periods`` periods.

    :meth:`filsim.scene.Scene.at_point` builds it; it is returned as a plain
    dict so that Snakemake can compare it between runs (a changed value reruns
    exactly the jobs it reaches). Validated here so a bad base scene fails
    while the DAG is built, before any job runs.
    """
    return canonical(Scene.from_dict(base or {}).at_point(mubar, sigma, periods).to_dict())


def cycles_params(cycles: dict[str, Any], sigma: str | float, mubar: str | float) -> dict:
    """The cycle-search settings of one grid point: ``cycles["search"]`` with the
    ``search`` of the matching ``cycles["points"]`` entry laid over it.

    A point matches when its ``sigma`` and ``mubar`` give the same
    :func:`grid_label` as the arguments (file-name labels or numbers), so a
    changed override reruns that point's search only. The schema has checked
    every key and value of both; raises ``ValueError`` for two entries naming
    the same point.
    """
    params = dict(cycles.get("search", {}))
    label = (grid_label(sigma), grid_label(mubar))
    found = None
    for entry in cycles.get("points", []) or []:
        if (grid_label(entry["sigma"]), grid_label(entry["mubar"])) != label:
            continue
        if found is not None:
            raise ValueError(f"cycles.points names sigma {label[0]}, mubar {label[1]} twice")
        found = entry
    if found is not None:
        params.update(found.get("search", {}))
    return canonical(params)


def run_batches(runs, *, bin_decades: float, runs_per_job: int) -> list[list[Any]]:
    """Short runs grouped into jobs so that a changed config reruns few of them.

    ``runs`` holds ``(group, mubar, item)`` triples. Runs share a job when they
    share a group and a mubar bin, ``floor(log10(mubar) / bin_decades)``; a bin
    holding more than ``runs_per_job`` runs is cut into as few consecutive jobs
    (in mubar) of nearly equal size as that allows. The bins are fixed in
    log10 mubar, not counted from the other values, so a value added to or
    removed from the config changes the jobs of its own bin only. Returns the
    jobs' items, each job in mubar order, the bins in the order of their first
    run in ``runs``.
    """
    if bin_decades <= 0 or runs_per_job < 1:
        raise ValueError(
            f"run_batches: bin_decades must be > 0 and runs_per_job >= 1, got "
            f"{bin_decades} and {runs_per_job}"
        )
    bins: dict[tuple, list[tuple[float, Any]]] = {}
    for group, mubar, item in runs:
        key = (group, math.floor(math.log10(float(mubar)) / bin_decades))
        bins.setdefault(key, []).append((float(mubar), item))
    jobs = []
    for members in bins.values():
        members.sort(key=lambda member: member[0])
        n_jobs = -(-len(members) // runs_per_job)
        bounds = [round(k * len(members) / n_jobs) for k in range(n_jobs + 1)]
        jobs.extend(
            [item for _, item in members[lo:hi]] for lo, hi in zip(bounds, bounds[1:], strict=False)
        )
    return jobs


@contextlib.contextmanager
def logged(path: str | Path, outputs=()) -> Iterator[None]:
    """Send stdout, stderr and the logging module to ``path`` for the block.

    The log always ends with a line of its own: the ``outputs`` written and
    the time taken, or the error that stopped the block (which is re-raised).
    """
    import time

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    with open(path, "w") as stream:
        handler = logging.StreamHandler(stream)
        root = logging.getLogger()
        root.addHandler(handler)
        root.setLevel(logging.INFO)
        try:
            with contextlib.redirect_stdout(stream), contextlib.redirect_stderr(stream):
                yield
        except BaseException as err:
            took = time.perf_counter() - start
            print(f"failed after {took:.3g} s: {type(err).__name__}: {err}", file=stream)
            raise
        else:
            took = time.perf_counter() - start
            names = ", ".join(str(o) for o in outputs) or "nothing"
            print(f"done in {took:.3g} s; wrote {names}", file=stream)
        finally:
            root.removeHandler(handler)


class ConfigError(ValueError):
    """A value of the workflow config breaks the schema; the message names the key."""


def _dotted(path) -> str:
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out or "the config"


def describe_schema_error(error) -> str:
    """One line for a ``jsonschema.ValidationError``: the dotted key, the value, what is allowed."""
    where, value, rule, bound = _dotted(error.absolute_path), error.instance, error.validator, None
    bound = error.validator_value
    allowed = {
        "minimum": f"must be >= {bound}",
        "exclusiveMinimum": f"must be > {bound}",
        "maximum": f"must be <= {bound}",
        "exclusiveMaximum": f"must be < {bound}",
        "enum": f"must be one of {bound}",
        "minItems": f"must have at least {bound} entries",
        "minProperties": "must set at least one key",
    }.get(rule)
    if rule == "type":
        kinds = bound if isinstance(bound, list) else [bound]
        allowed = f"must be of type {' or '.join(kinds)}"
        if "number" in kinds or "integer" in kinds:
            # the hint a scene key gives for the same mistake (filsim.scene)
            allowed += number_text_hint(value)
    elif rule == "additionalProperties":
        extra = sorted(set(value) - set(error.schema.get("properties", {})))
        return (
            f"config: {where}: unknown key {', '.join(extra)}; "
            f"allowed: {', '.join(sorted(error.schema.get('properties', {})))}"
        )
    elif rule == "required":
        return f"config: {where}: {error.message}"
    if allowed is None:
        return f"config: {where} = {value!r}: {error.message}"
    return f"config: {where} = {value!r}: {allowed}"


def validate_config(config: dict, schema: str | Path) -> None:
    """Validate the workflow config against its schema once, filling in the defaults.

    A value that breaks the schema raises :class:`ConfigError` with one line
    naming the dotted key, the value and what is allowed, instead of the
    validator's dump of the schema.
    """
    import yaml
    from jsonschema import Draft202012Validator
    from jsonschema.exceptions import best_match
    from snakemake.utils import validate

    schema = Path(schema).resolve()
    error = best_match(Draft202012Validator(yaml.safe_load(schema.read_text())).iter_errors(config))
    if error is not None:
        # the deepest of the alternatives names the key itself, not the section holding it
        deepest = max([error, *error.context], key=lambda e: len(e.absolute_path))
        raise ConfigError(describe_schema_error(deepest))
    validate(config, schema=str(schema))


def check_config_scenes(config: dict[str, Any]) -> None:
    """Build the scenes the config describes, so that a bad value stops the DAG with a
    :class:`ConfigError` naming its config key (``scene.filament.n_beads``,
    ``tracers.mubar``), not the rule file that would build the scene first."""
    from .mixing.study import mixing_scene
    from .scene import SceneError

    try:
        base = Scene.from_dict(config.get("scene") or {})
    except SceneError as err:
        raise ConfigError(f"config: scene.{err}") from None
    # the mixing study sets these scene keys from its own
    from_tracers = {"filament.mubar": "mubar", "flow.sigma": "sigma", "record.periods": "periods"}
    try:
        mixing_scene(base, config.get("tracers") or {})
    except SceneError as err:
        text = str(err)
        key = text.split(" = ", 1)[0].split(":", 1)[0]
        where = f"tracers.{from_tracers[key]}" if key in from_tracers else f"scene.{key}"
        raise ConfigError(f"config: {where}{text[len(key) :]}") from None
    cycles = config.get("cycles") or {}
    for point in cycles.get("points") or []:
        try:
            cycles_params(cycles, point["sigma"], point["mubar"])
        except ValueError as err:
            raise ConfigError(f"config: {err}") from None
