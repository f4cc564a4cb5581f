"""The report's figure captions render: their Jinja fields exist in both configs and
the reStructuredText parses without warnings or errors (docutils drops the rest of a
caption after an error, so a broken caption shows as a truncated one in the report)."""

from __future__ import annotations

import io
from pathlib import Path
from types import SimpleNamespace

import jinja2
import pytest
import yaml
from docutils import nodes
from docutils.core import publish_doctree
from snakemake.utils import update_config

ROOT = Path(__file__).resolve().parents[1]
CAPTIONS = sorted((ROOT / "workflow" / "report").glob("*.rst"))


def _problems(text: str) -> list[str]:
    """Warnings and errors docutils reports for ``text``, and the spans it marked as
    problematic (some, like an undefined substitution, are reported only by a transform,
    not as a node in the tree)."""
    stream = io.StringIO()
    tree = publish_doctree(
        text, settings_overrides={"report_level": 2, "halt_level": 5, "warning_stream": stream}
    )
    marked = [f"problematic: {node.astext()}" for node in tree.findall(nodes.problematic)]
    return marked + [line for line in stream.getvalue().splitlines() if line.strip()]


def test_problem_detector_flags_a_broken_substitution():
    assert _problems("P(|dX_c| >= x)")
    assert not _problems("``P(|dX_c| >= x)``")


@pytest.mark.parametrize("config_name", ["config.yaml", "smoke.yaml"])
@pytest.mark.parametrize("caption", CAPTIONS, ids=lambda p: p.stem)
def test_caption_renders_cleanly(caption, config_name):
    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    if config_name != "config.yaml":
        # merged over config.yaml as Snakemake's --configfile does
        update_config(config, yaml.safe_load((ROOT / "config" / config_name).read_text()))
    snakemake = SimpleNamespace(
        config=config, wildcards=SimpleNamespace(study="spatial", sigma="1", mubar="335000")
    )
    template = jinja2.Environment(undefined=jinja2.StrictUndefined).from_string(caption.read_text())
    assert _problems(template.render(snakemake=snakemake)) == []
