"""Report pages, the results snapshot and the phase table (filsim.report.pages, tables)."""

from __future__ import annotations

import hashlib
from pathlib import Path

import pytest
import yaml

from filsim.report import pages

ROOT = Path(__file__).resolve().parents[1]
CAPTIONS = ROOT / "workflow" / "report"


def _config(name: str = "config.yaml") -> dict:
    from snakemake.utils import update_config

    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    if name != "config.yaml":
        update_config(config, yaml.safe_load((ROOT / "config" / name).read_text()))
    return config


TABLES = {
    "t1": dict(
        name="t1", csv="results/tables/t1.csv", title="T1", section="model", result="Table I",
        caption="table1.rst", md=None,
    ),
}  # fmt: skip


def test_markdown_and_html_tables_escape_their_cells():
    header, rows = ["a|b", "c"], [["1 | 2", "<x>"]]
    md = pages.markdown_table(header, rows).splitlines()
    assert md[0] == r"| a\|b | c |" and md[1] == "| --- | --- |" and md[2] == r"| 1 \| 2 | <x> |"
    table = pages.html_table(header, rows)
    assert "<td>&lt;x&gt;</td>" in table and "<x>" not in table


def test_sections_sort_in_the_papers_order():
    """The report sorts its sections by name; their numbers keep the paper's order."""
    names = list(pages.REPORT_SECTIONS.values())
    assert sorted(names) == names


def test_pages_follow_the_config_and_have_their_captions():
    config = _config()
    listed = pages.report_pages(config, TABLES, ["0.75", "1"], ["33500", "1.67e+06"])
    paths = [p["path"] for p in listed]
    assert len(paths) == len(set(paths))
    assert "results/report/continuation.html" in paths
    assert "results/report/tables/t1.html" in paths
    assert {f"results/report/bench/{s}.html" for s in config["bench"]} <= set(paths)
    for page in listed:
        assert (CAPTIONS / page["caption"]).is_file()
        assert page["category"] in pages.REPORT_SECTIONS.values()
        assert len(page["labels"]) == 1  # one label: the report shows no toggles
    # shapes sort by mubar, not by the text of the mubar label
    shapes = [p for p in listed if p["subcategory"] == "sigma = 1"]
    labels = [p["labels"]["mubar"] for p in shapes]
    assert sorted(labels) == labels and labels[0].endswith("3.35e+04")
    # the mixing study at each of tracers.points, its figures named after the point
    point = [p for p in listed if p["path"].endswith("fig5c_msd_sigma0.75_mubar1.67e+06.html")]
    assert [p["source"] for p in point] == ["results/figures/fig5c_msd_sigma0.75_mubar1.67e+06.png"]
    assert point[0]["labels"]["result"].endswith("at sigma 0.75, mubar 1.67e+06")
    config["cycles"]["continuation"] = None
    config["tracers"]["points"] = []
    listed = pages.report_pages(config, {}, ["1"], ["33500"])
    assert "results/report/continuation.html" not in [p["path"] for p in listed]
    assert not [p for p in listed if "_sigma" in p["path"]]


def test_figure_page_embeds_the_image_below_its_caption(tmp_path):
    png = tmp_path / "f.png"
    png.write_bytes(b"\x89PNG fake")
    text = pages.figure_page(png, "Figure 9: a <test>", "A caption with ``code``.")
    assert "<h1>Figure 9: a &lt;test&gt;</h1>" in text
    caption = text.index("A caption with")
    image = text.index("data:image/png;base64,")
    assert caption < image


def test_caption_renders_with_the_config():
    text = pages.render_caption(CAPTIONS / "fig2a.rst", _config("smoke.yaml"))
    assert "{{" not in text and "the base run (10 periods" in text


def test_snapshot_copies_tables_with_provenance(tmp_path):
    src = tmp_path / "results"
    src.mkdir()
    (src / "a.csv").write_bytes(b"x,y\r\n1,2\r\n3,4\r\n")  # as csv.writer writes
    (src / "b.csv").write_text("k\nv\n")
    (src / "b.md").write_text("| k |\n| --- |\n| v (own rendering) |\n")
    tables = [
        {"name": "a", "title": "Table A", "csv": src / "a.csv"},
        {"name": "b", "title": "Table B", "csv": src / "b.csv", "md": src / "b.md"},
    ]
    dest = tmp_path / "snap"
    config = {"grid": {"mubar": [1.0], "sigma": [2.0]}}
    record = pages.write_snapshot(tables, dest, configfiles=["c1.yaml", "c2.yaml"], config=config)
    assert (dest / "a.csv").read_bytes() == (src / "a.csv").read_bytes()
    a_md = (dest / "a.md").read_text()
    assert a_md.startswith("# Table A") and "c1.yaml + c2.yaml" in a_md
    assert "| 3 | 4 |" in a_md
    assert "(own rendering)" in (dest / "b.md").read_text()
    saved = yaml.safe_load((dest / "provenance.yaml").read_text())
    assert saved["config"] == config and saved["configfiles"] == ["c1.yaml", "c2.yaml"]
    assert saved["tables"]["a"]["rows"] == 2
    assert saved["tables"]["a"]["sha256"] == hashlib.sha256(b"x,y\r\n1,2\r\n3,4\r\n").hexdigest()
    assert saved == yaml.safe_load(yaml.safe_dump(record))
    index = (dest / "README.md").read_text()
    assert "[Table A](a.md)" in index and "[b.csv](b.csv)" in index


@pytest.mark.parametrize(
    "code, period, label",
    [(0, 1, "straight"), (2, 3, "periodic-3"), (3, 0, "complex"), (-1, 0, "failed")],
)
def test_phase_label(code, period, label):
    from filsim.report.tables import phase_label

    assert phase_label(code, period) == label
