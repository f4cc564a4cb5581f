"""One source for every default: the workflow schema against the library, section by section.

The schema types and range-checks every section and fills the defaults of
keys a config leaves out. Where a library function also takes a section's
settings (so that it can be called without the workflow), it holds the same
defaults; these tests fail as soon as the two disagree.
"""

from __future__ import annotations

import copy
import dataclasses
from pathlib import Path

import pytest
import yaml
from snakemake.exceptions import WorkflowError
from snakemake.utils import validate

from filsim.dynamics.phase_files import PHASE_DEFAULTS
from filsim.mixing.study import SPEC_DEFAULTS
from filsim.orbits.grid_branches import BRANCH_DEFAULTS
from filsim.orbits.run_files import CONTINUATION_DEFAULTS, OPTIONAL_SEARCH_KEYS, SEARCH_DEFAULTS
from filsim.scene import OBSERVABLES, SECTIONS
from filsim.studies.bench import BENCH_DEFAULTS

ROOT = Path(__file__).resolve().parents[1]
SCHEMA_PATH = ROOT / "workflow" / "schemas" / "config.schema.yaml"
SCHEMA = yaml.safe_load(SCHEMA_PATH.read_text())


def _defaults(properties: dict) -> dict:
    return {k: v["default"] for k, v in properties.items() if "default" in v}


def _section(*path):
    node = SCHEMA
    for key in path:
        node = node["properties"][key]
    return node


def _validated(cfg: dict) -> dict:
    cfg = copy.deepcopy(cfg)
    validate(cfg, str(SCHEMA_PATH))
    return cfg


MINIMAL = {"grid": {"mubar": [3.35e5], "sigma": [1.0]}}


def test_phases_defaults_are_the_librarys():
    assert _defaults(_section("phases")["properties"]) == PHASE_DEFAULTS
    assert _validated(MINIMAL)["phases"] == PHASE_DEFAULTS


def test_search_defaults_are_the_librarys():
    search = _section("cycles", "search")
    stated = _defaults(search["properties"])
    assert stated == {k: v for k, v in SEARCH_DEFAULTS.items() if k not in OPTIONAL_SEARCH_KEYS}
    # the keys without a schema default are off in the library when left out
    assert set(SEARCH_DEFAULTS) - set(stated) == set(OPTIONAL_SEARCH_KEYS)
    assert all(SEARCH_DEFAULTS[k] in (0, None) for k in OPTIONAL_SEARCH_KEYS if k != "picard_basis")
    # every key is typed once, in $defs, and shared with the per-point overrides
    typed = SCHEMA["$defs"]["search"]["properties"]
    assert set(typed) == set(SEARCH_DEFAULTS)
    assert all("type" in v or "enum" in v for v in typed.values())
    assert search["$ref"] == "#/$defs/search"
    item = _section("cycles", "points")["items"]["properties"]["search"]
    assert item["$ref"] == "#/$defs/search" and "properties" not in item
    assert _validated(MINIMAL)["cycles"]["search"] == {
        k: v for k, v in SEARCH_DEFAULTS.items() if k not in OPTIONAL_SEARCH_KEYS
    }


def test_continuation_defaults_are_the_librarys():
    stated = _defaults(_section("cycles", "continuation")["properties"])
    assert stated == {k: v for k, v in CONTINUATION_DEFAULTS.items() if v is not None}
    cfg = {**MINIMAL, "cycles": {"continuation": {"sigma": 1.0, "mubar": 3e4, "period": 1}}}
    cfg["cycles"]["continuation"].update({"from": 3e4, "to": 3.3e4})
    filled = _validated(cfg)["cycles"]["continuation"]
    assert {k: filled[k] for k in stated} == stated


def test_branch_defaults_are_the_librarys():
    stated = _defaults(_section("cycles", "branches")["properties"])
    assert stated == BRANCH_DEFAULTS
    assert "branches" not in _validated(MINIMAL)["cycles"]  # absent: not run
    filled = _validated({**MINIMAL, "cycles": {"branches": {}}})["cycles"]["branches"]
    assert filled == BRANCH_DEFAULTS


def test_tracers_defaults_are_the_librarys():
    assert _defaults(_section("tracers")["properties"]) == SPEC_DEFAULTS


def test_bench_defaults_are_the_librarys():
    bench = _section("bench")["properties"]
    wp = bench["work_precision"]["properties"]
    assert _defaults(wp) == BENCH_DEFAULTS["work_precision"]
    assert _defaults(wp["cases"]["items"]["properties"]) == BENCH_DEFAULTS["case"]
    assert _defaults(bench["spatial"]["properties"]) == BENCH_DEFAULTS["spatial"]
    assert _defaults(bench["stiffness"]["properties"]) == BENCH_DEFAULTS["stiffness"]


def test_scene_sections_type_every_key_and_leave_defaults_to_the_scene():
    """The scene's defaults live in filsim.scene's dataclasses only: the schema types
    every key of every section (so a typo or a wrong type fails before any job runs)
    and states no default of its own."""
    scene = _section("scene")["properties"]
    assert set(scene) == set(SECTIONS)

    def check(props, klass, where):
        names = {f.name for f in dataclasses.fields(klass)}
        assert set(props) == names, where
        for f in dataclasses.fields(klass):
            node = props[f.name]
            assert "default" not in node, f"{where}.{f.name}"
            if dataclasses.is_dataclass(f.default_factory if callable(f.default_factory) else None):
                check(node["properties"], f.default_factory, f"{where}.{f.name}")
            else:
                assert "type" in node or "enum" in node, f"{where}.{f.name}"

    for name, klass in SECTIONS.items():
        node = scene[name]
        assert node["additionalProperties"] is False
        check(node["properties"], klass, name)
    observables = scene["record"]["properties"]["observables"]["items"]["enum"]
    assert observables == list(OBSERVABLES)


@pytest.mark.parametrize(
    ("where", "value"),
    [
        (("scene", "filament", "n_beads"), 2),
        (("scene", "filament", "nbeads"), 32),
        (("scene", "flow", "sigma"), -1.0),
        (("scene", "integrator", "rtol"), 1.0),
        (("scene", "record", "observables"), ["colour"]),
        (("cycles", "search", "max_iter"), 0),
        (("cycles", "search", "jvp"), "exact"),
    ],
)
def test_a_bad_value_anywhere_fails_validation(where, value):
    cfg = copy.deepcopy(MINIMAL)
    node = cfg
    for key in where[:-1]:
        node = node.setdefault(key, {})
    node[where[-1]] = value
    with pytest.raises(WorkflowError):
        _validated(cfg)


def test_a_points_search_is_checked_by_the_same_schema():
    """A per-point override is typed and range-checked like the common search
    (once by hand in filsim.workflow.cycles_params, which only named unknown keys)."""
    point = {"sigma": 1.0, "mubar": 1.67e6, "search": {"pmax": 6}}
    cfg = {**MINIMAL, "cycles": {"points": [point]}}
    with pytest.raises(WorkflowError, match="pmax"):
        _validated(cfg)
    point["search"] = {"p_max": 0}
    with pytest.raises(WorkflowError):
        _validated(cfg)
    point["search"] = {"p_max": 6, "polish_iter": 2}
    filled = _validated(cfg)["cycles"]["points"][0]["search"]
    assert filled == {"p_max": 6, "polish_iter": 2}  # an override gets no defaults
