"""Report pages, and the committed snapshot of the results tables.

Snakemake's report shows an HTML result inline, but a figure's caption only
in a side panel and a CSV table only as a download. A *page* is one
self-contained HTML file with a title, the caption and the content: a PNG
figure (embedded as a data URI) or a CSV table (as an HTML table). The
workflow marks the pages for the report (``workflow/rules/report.smk``), so
each caption stands next to what it describes.

The *snapshot* (:func:`write_snapshot`, ``rule publish``) copies small CSV
tables from ``results/`` into a folder that is committed (``docs/results`` in
the paper config), each with a Markdown rendering, plus ``README.md`` (an
index saying which config produced it) and ``provenance.yaml`` (config files
and values, git revision, versions, date, and each table's source and
SHA-256). The numbers quoted in ``docs/`` then come from a run, not from
typing, and a rerun rewrites them.
"""

from __future__ import annotations

import base64
import csv
import hashlib
import html
from datetime import UTC, datetime
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import yaml

from ..io import provenance
from .tables import _atomic_text

# --------------------------------------------------------------------------
# tables as text
# --------------------------------------------------------------------------


def read_table(path: str | Path) -> tuple[list[str], list[list[str]]]:
    """Header and rows of a CSV file, as text."""
    with open(path, newline="") as stream:
        rows = list(csv.reader(stream))
    if not rows:
        return [], []
    return rows[0], rows[1:]


def _md_cell(text: str) -> str:
    return text.replace("|", r"\|").replace("\n", " ")


def markdown_table(header: list[str], rows: list[list[str]]) -> str:
    """A GitHub-flavoured Markdown table (pipes in cells escaped)."""
    lines = [
        "| " + " | ".join(_md_cell(h) for h in header) + " |",
        "| " + " | ".join("---" for _ in header) + " |",
    ]
    lines += ["| " + " | ".join(_md_cell(c) for c in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def html_table(header: list[str], rows: list[list[str]]) -> str:
    """An HTML table, every cell escaped."""
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "\n".join(
        "<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in row) + "</tr>" for row in rows
    )
    return f"<table>\n<thead><tr>{head}</tr></thead>\n<tbody>\n{body}\n</tbody>\n</table>"


# --------------------------------------------------------------------------
# captions and pages
# --------------------------------------------------------------------------


def render_caption(template_path: str | Path, config: dict, wildcards: Any = None) -> str:
    """A caption file's reStructuredText with its Jinja fields filled in.

    The fields are those Snakemake offers a report caption:
    ``snakemake.config[...]`` and ``snakemake.wildcards.NAME``.
    """
    import jinja2

    env = jinja2.Environment(undefined=jinja2.StrictUndefined)
    template = env.from_string(Path(template_path).read_text())
    return template.render(snakemake=SimpleNamespace(config=config, wildcards=wildcards))


def rst_to_html(text: str) -> str:
    """The HTML body of a reStructuredText fragment."""
    from docutils.core import publish_parts
    from docutils.writers import html5_polyglot

    settings = {"report_level": 5, "halt_level": 5, "embed_stylesheet": False}
    parts = publish_parts(text, writer=html5_polyglot.Writer(), settings_overrides=settings)
    return parts["body"]


_STYLE = """
body { font-family: sans-serif; max-width: 72rem; margin: 1.5rem auto; padding: 0 1rem;
       color: #1e293b; line-height: 1.45; }
h1 { font-size: 1.3rem; margin-bottom: 0.4rem; }
.caption { max-width: 60rem; margin-bottom: 1rem; }
img { max-width: 100%; height: auto; }
table { border-collapse: collapse; font-size: 0.85rem; }
th, td { border: 1px solid #cbd5e1; padding: 0.2rem 0.5rem; text-align: left; }
thead th { background: #e2e8f0; position: sticky; top: 0; }
tbody tr:nth-child(even) { background: #f8fafc; }
.source { color: #64748b; font-size: 0.8rem; margin-top: 1rem; }
"""


def _page(title: str, caption_rst: str, content: str, source: str) -> str:
    return (
        "<!DOCTYPE html>\n<html lang='en'>\n<head>\n<meta charset='utf-8'>\n"
        f"<title>{html.escape(title)}</title>\n<style>{_STYLE}</style>\n</head>\n<body>\n"
        f"<h1>{html.escape(title)}</h1>\n"
        f"<div class='caption'>{rst_to_html(caption_rst)}</div>\n"
        f"{content}\n"
        f"<p class='source'>{html.escape(source)}</p>\n</body>\n</html>\n"
    )


def figure_page(png_path: str | Path, title: str, caption_rst: str) -> str:
    """An HTML page with the PNG figure embedded below its title and caption."""
    data = base64.b64encode(Path(png_path).read_bytes()).decode("ascii")
    content = f"<img alt='{html.escape(title)}' src='data:image/png;base64,{data}'>"
    return _page(title, caption_rst, content, f"figure: {png_path} (PDF beside it)")


def table_page(csv_path: str | Path, title: str, caption_rst: str) -> str:
    """An HTML page with the CSV table below its title and caption."""
    header, rows = read_table(csv_path)
    return _page(title, caption_rst, html_table(header, rows), f"table: {csv_path}")


def write_page(path: str | Path, text: str) -> None:
    """Write a page atomically."""
    _atomic_text(path, text)


# --------------------------------------------------------------------------
# the report's catalogue
# --------------------------------------------------------------------------

# The report's sections, in the paper's order (the report sorts them by name).
REPORT_SECTIONS = {
    "claims": "0. The paper's claims",
    "model": "1. Model (paper sec. II)",
    "phases": "2. Dynamical phases (sec. III, fig. 2A)",
    "map": "3. Stroboscopic map and its cycles (sec. III.A)",
    "period3": "4. Period three and the Theta map (sec. III.B)",
    "mixing": "5. Mixing of passive tracers (sec. III.C)",
    "accuracy": "6. What accuracy costs (beyond the paper)",
    "shapes": "7. Shapes at every grid point",
}

# figure name (results/figures/{name}.png) -> section, label in the report's list,
# page title, caption file (workflow/report/); within a section the report sorts
# by label, so the labels start with the paper's numbering
FIGURE_PAGES = {
    "fig1_setup": ("model", "Fig. 1: the set-up", "Figure 1: the set-up", "fig1.rst"),
    "fig2a_phase_diagram": (
        "phases",
        "Fig. 2A phase diagram",
        "Figure 2A: phase diagram",
        "fig2a.rst",
    ),
    "fig2a_drag_comparison": (
        "phases",
        "Fig. 2A with Rotne-Prager drag",
        "Figure 2A with local and with Rotne-Prager drag",
        "drag.rst",
    ),
    "fig2b_leading_period": (
        "map",
        "Fig. 2B: leading period",
        "Figure 2B: leading period of the cycles in Sharkovskii's order",
        "fig2b.rst",
    ),
    "fig3ab_orbit": (
        "period3",
        "Fig. 3A-B: a periodic orbit",
        "Figure 3A-B: a periodic orbit in real space and in kappa(s)",
        "fig3ab.rst",
    ),
    "continuation": (
        "period3",
        "Fig. 3A-B, continued: where the orbit ends",
        "A periodic orbit followed in mubar to where it ends",
        "continuation.rst",
    ),
    "fig3c_theta_map": (
        "period3",
        "Fig. 3C: period three in Theta",
        "Figure 3C: period three in Theta",
        "fig3c.rst",
    ),
    "fig4_bifurcation": (
        "period3",
        "Fig. 4: bifurcation diagram",
        "Figure 4: bifurcation diagram of Theta",
        "fig4.rst",
    ),
    "fig5ab_tracers": (
        "mixing",
        "Fig. 5A-B: tracers at t = 0 and later",
        "Figure 5A-B: passive tracers",
        "fig5ab.rst",
    ),
    "fig5c_msd": (
        "mixing",
        "Fig. 5C: mean square displacement",
        "Figure 5C: mean square displacement",
        "fig5c.rst",
    ),
    "fig5_cpdf": (
        "mixing",
        "Sec. III.C text: tails of the displacements",
        "Tails of the per-cycle displacements (section III.C)",
        "fig5_cpdf.rst",
    ),
    "fig5_window_state": (
        "mixing",
        "Sec. III.C text: the filament's state over the tracer window",
        "The filament's state over the tracer window, block by block",
        "fig5_window_state.rst",
    ),
    "fig4_theta_return_maps": (
        "period3",
        "Fig. 4, continued: Theta return maps",
        "Theta return maps at complex points of fig. 4",
        "fig4_return_maps.rst",
    ),
    "table2_classes": (
        "map",
        "Table II: every entry by class",
        "Table II entry by entry, coloured by class",
        "table2_classes.rst",
    ),
    "tracers_bench": (
        "accuracy",
        "What the tracer advection costs",
        "Tracer advection: cost per step controller and thread count",
        "tracers_bench.rst",
    ),
}

# the mixing study's figures (rule tracers_figure's outputs by the script's key), drawn
# for the tracers section's own point and, named after it, for each of tracers.points
MIXING_FIGURES = {
    "tracers": "fig5ab_tracers",
    "msd": "fig5c_msd",
    "cpdf": "fig5_cpdf",
    "state": "fig5_window_state",
}

BENCH_TITLES = {
    "work_precision": "work-precision: error against cost, per integrator",
    "spatial": "spatial: cost and error against N",
    "stiffness": "stiffness: steps per period against mubar",
    "profile": "profile: where a step's time goes",
}


def report_pages(
    config: dict[str, Any], tables: dict[str, dict], sigmas: list[str], mubars: list[str]
) -> list[dict[str, Any]]:
    """Every page of a config's report, in the order of the paper.

    ``tables``: the registered results tables (name -> dict with ``csv``,
    ``title``, ``section``, ``result``, ``caption``); ``sigmas``, ``mubars``:
    the grid's file-name labels. Each page is a dict with ``path`` (the HTML
    page), ``source`` (PNG or CSV), ``kind`` (figure or table), ``title``,
    ``category`` and ``subcategory`` (the report's), ``labels`` (one label,
    so the report shows no toggles) and ``caption`` (a file of
    workflow/report). The figure set follows the config (bench studies,
    continuation).
    """
    import math

    pages = []

    def add(path, source, kind, title, section, labels, caption, subcategory=None):
        pages.append(
            dict(
                path=path,
                source=source,
                kind=kind,
                title=title,
                category=REPORT_SECTIONS[section],
                subcategory=subcategory,
                labels=labels,
                caption=caption,
            )
        )

    for name, (section, label, title, caption) in FIGURE_PAGES.items():
        if name == "continuation" and not config["cycles"].get("continuation"):
            continue
        source = f"results/figures/{name}.png"
        add(
            f"results/report/{name}.html",
            source,
            "figure",
            title,
            section,
            {"result": label},
            caption,
        )
    # the same study at more points (tracers.points): its figures with the point's name
    from ..mixing.study import mixing_points

    for study in mixing_points(config["tracers"])[1:]:
        point = "sigma {sigma:g}, mubar {mubar:g}".format(**study["spec"])
        for name in MIXING_FIGURES.values():
            section, label, title, caption = FIGURE_PAGES[name]
            add(
                f"results/report/{name}{study['suffix']}.html",
                f"results/figures/{name}{study['suffix']}.png",
                "figure",
                f"{title}, at {point}",
                section,
                {"result": f"{label}, at {point}"},
                caption,
            )
    for name, table in tables.items():
        if not table.get("report_page", True):
            continue  # its own rule marks it for the report
        add(
            f"results/report/tables/{name}.html",
            table["csv"],
            "table",
            table["title"],
            table["section"],
            {"result": table["result"]},
            table["caption"],
        )
    for study, title in BENCH_TITLES.items():
        if study in config["bench"]:
            add(
                f"results/report/bench/{study}.html",
                f"results/figures/bench/{study}.png",
                "figure",
                f"What accuracy costs: {title}",
                "accuracy",
                {"study": title},
                "bench.rst",
            )
    if config["cycles"].get("branches"):
        for sigma in sigmas:
            add(
                f"results/report/branches/sigma{sigma}.html",
                f"results/figures/branches/sigma{sigma}.png",
                "figure",
                f"Periodic orbits followed up the column sigma = {sigma}",
                "map",
                {"result": f"Branches at sigma = {sigma}"},
                "branches.rst",
            )
    for sigma in sigmas:
        for mubar in mubars:
            value = float(mubar)
            add(
                f"results/report/shapes/sigma{sigma}/mubar{mubar}.html",
                f"results/figures/shapes/sigma{sigma}/mubar{mubar}.png",
                "figure",
                f"Shapes at sigma = {sigma}, mubar = {value:.3g}",
                "shapes",
                {"mubar": f"10^{math.log10(value):.2f} = {value:.3g}"},
                "shapes.rst",
                subcategory=f"sigma = {sigma}",
            )
    return pages


def write_report_pages(pages: list[dict], config: dict, caption_dir: str | Path) -> None:
    """Write every page of :func:`report_pages`, its caption rendered with ``config``."""
    for page in pages:
        caption = render_caption(Path(caption_dir) / page["caption"], config)
        render = figure_page if page["kind"] == "figure" else table_page
        write_page(page["path"], render(page["source"], page["title"], caption))
        print(f"{page['path']}: {page['title']}")


# --------------------------------------------------------------------------
# the snapshot of results tables
# --------------------------------------------------------------------------


def _sha256(path: str | Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def write_snapshot(
    tables: list[dict[str, Any]],
    dest: str | Path,
    *,
    configfiles: list[str],
    config: dict[str, Any],
) -> dict[str, Any]:
    """Copy results tables into ``dest`` with Markdown renderings and their provenance.

    ``tables``: one dict per table with ``name``, ``title``, ``csv`` (the
    results file) and optionally ``md`` (a Markdown rendering written by the
    table's own rule, used instead of one rendered here). Writes
    ``dest/{name}.csv`` (a byte copy), ``dest/{name}.md`` (title, source and
    provenance line, table), ``dest/README.md`` and ``dest/provenance.yaml``.
    ``configfiles``: the config files in the order they were read, each merged
    over the ones before (written joined by ``+``). Returns the provenance record.
    """
    dest = Path(dest)
    prov = provenance()
    created = prov.get("created_utc") or datetime.now(UTC).isoformat(timespec="seconds")
    revision = prov.get("git_revision", "unknown")
    short = revision[:12] + ("+dirty" if revision.endswith("+dirty") else "")
    stamp = (
        f"Written by the workflow's `publish` rule from a run with"
        f" {' + '.join(configfiles) or 'the default config'}, filsim {prov.get('filsim_version')}"
        f" at git revision {short}, {created}."
    )
    record: dict[str, Any] = {
        **prov,
        "created_utc": created,
        "configfiles": list(configfiles),
        "tables": {},
        "config": config,
    }
    for table in tables:
        name, source = table["name"], Path(table["csv"])
        # decoded without newline translation, so the copy is byte for byte
        _atomic_text(dest / f"{name}.csv", source.read_bytes().decode("utf-8"))
        header, rows = read_table(source)
        if table.get("md"):
            body = Path(table["md"]).read_text()
        else:
            body = markdown_table(header, rows)
        md = f"# {table['title']}\n\nFrom `{source}`. {stamp}\n\n{body}"
        _atomic_text(dest / f"{name}.md", md)
        record["tables"][name] = {
            "title": table["title"],
            "source": str(source),
            "sha256": _sha256(source),
            "rows": len(rows),
        }
    _atomic_text(dest / "provenance.yaml", yaml.safe_dump(record, sort_keys=False))
    index = [
        "# Results snapshot",
        "",
        "Small tables copied from `results/` by the workflow's `publish` rule, so that",
        "the numbers quoted in the documentation come from a run. Do not edit by hand:",
        "rerun the workflow (`snakemake --cores all`, see docs/workflow.md) and commit.",
        "",
        stamp,
        "`provenance.yaml` holds the full configuration, the package versions and",
        "each table's source and SHA-256.",
        "",
        "| table | CSV | rows |",
        "| --- | --- | --- |",
    ]
    for table in tables:
        name = table["name"]
        rows = record["tables"][name]["rows"]
        index.append(f"| [{table['title']}]({name}.md) | [{name}.csv]({name}.csv) | {rows} |")
    _atomic_text(dest / "README.md", "\n".join(index) + "\n")
    return record
