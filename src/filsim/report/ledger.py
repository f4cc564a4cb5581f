"""The ledger's machinery: results files, verdicts, rows, and the CSV/Markdown/HTML writers.

The claims themselves, each with the criterion that judges it, are in
:mod:`filsim.report.claims`. A criterion is a function of :class:`Results`
that returns a :class:`Verdict`. It reads what it needs through
:class:`Results`, which raises :class:`Untested` when a results file (or what
the criterion needs in it) is absent: :func:`evaluate` then writes the row as
*untested*, with what would test it, instead of failing.
"""

from __future__ import annotations

import csv
import fnmatch
import html
import io
import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from ..scene import grid_label
from .tables import _atomic_text

CONFIRMED = "confirmed"
PARTLY = "partly confirmed"
NOT_CONFIRMED = "not confirmed"
CONTRADICTED = "contradicted"
UNTESTED = "untested"
STATUSES = (CONFIRMED, PARTLY, NOT_CONFIRMED, CONTRADICTED, UNTESTED)
STATUS_MEANINGS = {
    CONFIRMED: "our results show it",
    PARTLY: "our results show part of it, or show it under some conditions only",
    NOT_CONFIRMED: "searched for and not found",
    CONTRADICTED: "our results are evidence against it",
    UNTESTED: "no results file tests it yet",
}

# The results files the criteria read: relative path (``{sigma}``/``{mubar}``
# are grid labels; a ``*`` pattern matches several files) and the rule that
# writes it when the workflow does not say. Some are written by analyses that
# are optional here: the criteria use them when present and fall back on
# what the other files hold.
FILES: dict[str, tuple[str, str]] = {
    "phases": ("phases.nc", "phase_diagram"),
    "phase_point": ("phases/sigma{sigma}/mubar{mubar}.nc", "phases"),
    "phase_points": ("phases/sigma*/mubar*.nc", "phases"),
    "run_point": ("runs/sigma{sigma}/mubar{mubar}.nc", "simulate"),
    "runs": ("runs/sigma*/mubar*.nc", "simulate"),
    "phase_robustness": ("tables/phase_robustness.csv", "phase_robustness"),
    "table2": ("tables/table2_vs_paper.csv", "table2"),
    "table2_classes": ("tables/table2_entries.csv", "table2"),
    "cycles_point": ("cycles/sigma{sigma}/mubar{mubar}.nc", "cycles"),
    "cycles": ("cycles/sigma*/mubar*.nc", "cycles"),
    "continuation": ("continuation/continuation.nc", "continuation"),
    "drag": ("drag_comparison.nc", "drag_comparison"),
    "spatial": ("bench/spatial.nc", "bench"),
    "work_precision": ("bench/work_precision.nc", "bench"),
    "theta": ("theta/sigma{sigma}*.nc", "bifurcation"),
    "mixing": ("tracers/mixing.nc", "tracers"),
    "mixing_summary": ("tables/mixing_summary.csv", "mixing_summary"),
}


def workflow_sources(rules, candidates: Iterable[str], results: str = "results") -> dict[str, str]:
    """{results file a criterion may read: the rule that writes it}, for a Snakemake workflow.

    ``rules``: the workflow's rules (``workflow.rules``); ``candidates``: the
    paths of its per-point and per-study files. Every output of a rule that
    has no wildcards and matches a pattern of :data:`FILES` is added, so that
    an optional analysis counts as soon as a rule writes it. Kept: the paths
    some rule other than ``claims`` produces.
    """
    patterns = [
        f"{results}/{pattern.replace('{sigma}', '*').replace('{mubar}', '*')}"
        for pattern, _ in FILES.values()
    ]
    rules = [r for r in rules if r.name != "claims"]
    paths = list(candidates)
    for rule in rules:
        for out in rule.output:
            name = str(out)
            if "{" not in name and any(fnmatch.fnmatch(name, p) for p in patterns):
                paths.append(name)
    sources = {}
    for path in dict.fromkeys(paths):
        producer = next((r.name for r in rules if r.is_producer(path)), None)
        if producer is not None:
            sources[path] = producer
    return sources


def file_label(value: float) -> str:
    """A grid value as the workflow writes it in file names (``3.35e5`` -> ``335000``):
    :func:`filsim.scene.grid_label`."""
    return grid_label(value)


class Untested(Exception):
    """What a criterion needs is not there; ``str(self)`` says what is missing."""


class Row(dict):
    """A CSV row whose missing column raises :class:`Untested` naming the file and column."""

    def __init__(self, values: dict, source: str):
        super().__init__(values)
        self.source = source

    def __missing__(self, key):
        raise Untested(f"{self.source} has no column {key!r}")

    def first(self, *names: str) -> str:
        """The value of the first of ``names`` that the row has."""
        for name in names:
            if name in self:
                return self[name]
        return self[names[0]]


@dataclass(frozen=True)
class Verdict:
    """A criterion's outcome: status, the number measured, its conditions, and why."""

    status: str
    measured: str
    conditions: str
    why: str

    def __post_init__(self):
        if self.status not in STATUSES:
            raise ValueError(f"`status` must be one of {STATUSES}, got {self.status!r}")


@dataclass(frozen=True)
class Claim:
    """One claim of the paper: where it is made, our wording, the criterion and its code."""

    id: str
    where: str
    text: str
    criterion: str  # the rule of ``judge`` in words
    test_by: str  # what would test it, for an untested row
    judge: Callable[[Results], Verdict]

    @property
    def module(self) -> str:
        """The module that defines the criterion."""
        return self.judge.__module__


class Results:
    """Read access to a results folder, recording which files a criterion used.

    ``files``: the paths the workflow declared (a criterion sees no other, so
    that a stale file from an older grid does not count); None: every file
    under ``root``. ``producers``: path -> rule name, as the workflow knows it.
    """

    def __init__(self, root, files: Iterable | None = None, producers: dict | None = None):
        self.root = Path(root)
        self.files = None if files is None else {Path(f).resolve() for f in files}
        self.producers = {Path(k).resolve(): v for k, v in (producers or {}).items()}
        self.used: dict[str, str] = {}  # shown path -> rule
        self._cache: dict[Path, object] = {}

    def _pattern(self, key: str, sigma=None, mubar=None) -> str:
        pattern = FILES[key][0]
        if "{" in pattern:
            pattern = pattern.format(
                sigma="*" if sigma is None else file_label(sigma),
                mubar="*" if mubar is None else file_label(mubar),
            )
        return pattern

    def _declared(self, path: Path) -> bool:
        return path.is_file() and (self.files is None or path.resolve() in self.files)

    def _note(self, key: str, shown: str, paths: Sequence[Path]) -> None:
        rules = {self.producers.get(p.resolve(), FILES[key][1]) for p in paths}
        self.used[shown] = ", ".join(sorted(rules))

    def paths(self, key: str, sigma=None, mubar=None) -> list[Path]:
        """The declared files of ``key`` (sorted); [] when none (not an error)."""
        pattern = self._pattern(key, sigma, mubar)
        return [p for p in sorted(self.root.glob(pattern)) if self._declared(p)]

    def has(self, key: str, sigma=None, mubar=None) -> bool:
        return bool(self.paths(key, sigma, mubar))

    def shown(self, key: str, sigma=None, mubar=None) -> str:
        return f"{self.root.name}/{self._pattern(key, sigma, mubar)}"

    def path(self, key: str, sigma=None, mubar=None) -> Path:
        """The one file of ``key`` (the first of a pattern), or :class:`Untested`."""
        found = self.paths(key, sigma, mubar)
        if not found:
            shown = self.shown(key, sigma, mubar)
            self.used[f"{shown} (missing)"] = FILES[key][1]
            raise Untested(f"{shown} is missing")
        return found[0]

    def dataset(self, key: str, sigma=None, mubar=None, path: Path | None = None):
        """A NetCDF file of ``key`` read into memory (cached)."""
        from ..io import read_dataset

        path = path or self.path(key, sigma, mubar)
        self._note(key, f"{self.root.name}/{path.relative_to(self.root)}", [path])
        if path not in self._cache:
            self._cache[path] = read_dataset(path)
        return self._cache[path]

    def datasets(self, key: str) -> list:
        """Every declared file of a pattern ``key``, read (the pattern is noted once)."""
        from ..io import read_dataset

        found = self.paths(key)
        if not found:
            self.used[f"{self.shown(key)} (missing)"] = FILES[key][1]
            raise Untested(f"no {self.shown(key)} file")
        self._note(key, f"{self.shown(key)} ({len(found)} files)", found)
        out = []
        for path in found:
            if path not in self._cache:
                self._cache[path] = read_dataset(path)
            out.append(self._cache[path])
        return out

    def table(self, key: str) -> list[Row]:
        """A CSV file of ``key`` as :class:`Row` s of text (cached)."""
        path = self.path(key)
        shown = f"{self.root.name}/{path.relative_to(self.root)}"
        self._note(key, shown, [path])
        if path not in self._cache:
            with path.open(newline="") as stream:
                self._cache[path] = [Row(row, shown) for row in csv.DictReader(stream)]
        return self._cache[path]


# --------------------------------------------------------------------------
# rows
# --------------------------------------------------------------------------

COLUMNS = (
    "id",
    "where",
    "claim",
    "status",
    "measured",
    "conditions",
    "source",
    "rule",
    "criterion",
    "why",
)


def evaluate(claim: Claim, results: Results) -> dict[str, str]:
    """One ledger row: the claim judged on ``results`` (untested when a file is missing)."""
    results.used = {}
    try:
        verdict = claim.judge(results)
    except Untested as missing:
        verdict = Verdict(
            UNTESTED,
            "not measured",
            "not run",
            f"{missing}; would be tested by {claim.test_by}.",
        )
    used = results.used or {"none": "none"}
    return {
        "id": claim.id,
        "where": claim.where,
        "claim": claim.text,
        "status": verdict.status,
        "measured": verdict.measured,
        "conditions": verdict.conditions,
        "source": "; ".join(used),
        "rule": ", ".join(sorted({r for v in used.values() for r in v.split(", ")})),
        "criterion": claim.criterion,
        "why": verdict.why,
    }


def ledger(claims: Sequence[Claim], results: Results) -> list[dict[str, str]]:
    """Every claim judged, in order; ids must be unique."""
    ids = [c.id for c in claims]
    if len(set(ids)) != len(ids):
        raise ValueError(f"claim ids are not unique: {ids}")
    return [evaluate(c, results) for c in claims]


def status_counts(rows: Sequence[dict]) -> dict[str, int]:
    return {s: sum(r["status"] == s for r in rows) for s in STATUSES}


# --------------------------------------------------------------------------
# writers
# --------------------------------------------------------------------------


def _md_cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def summary_markdown(rows: Sequence[dict], link: str) -> str:
    """The counts per status as a small Markdown table, linking to the ledger at ``link``."""
    counts = status_counts(rows)
    lines = [
        f"The paper's claims, checked against this reproduction's results "
        f"([the ledger]({link}), {len(rows)} claims):",
        "",
        "| status | claims | meaning |",
        "| --- | --- | --- |",
    ]
    for status in STATUSES:
        lines.append(f"| {status} | {counts[status]} | {STATUS_MEANINGS[status]} |")
    return "\n".join(lines) + "\n"


def ledger_markdown(rows: Sequence[dict], provenance: dict[str, str]) -> str:
    """The ledger as Markdown: the counts, one table of the claims, then each claim's criterion."""
    lines = [
        "# The paper's claims, one by one",
        "",
        "Each row is one claim of the paper, in our words. Its status is computed from the "
        "results files named in the row by the criterion given below the table "
        "(`filsim.report.claims`); a rerun with new results rewrites this file.",
        "",
        summary_markdown(rows, "#claims"),
        '<a id="claims"></a>',
        "",
        "| id | where | claim | status | measured | conditions | why |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        cells = [r[k] for k in ("id", "where", "claim")]
        cells += [f"**{r['status']}**", r["measured"], r["conditions"], r["why"]]
        lines.append("| " + " | ".join(_md_cell(c) for c in cells) + " |")
    lines += ["", "## Criteria and sources", ""]
    for r in rows:
        lines.append(f"- **{r['id']}**: {r['criterion']} Source: {r['source']} (rule {r['rule']}).")
    lines += ["", "## Provenance", ""]
    lines += [f"- {k}: {v}" for k, v in provenance.items()]
    return "\n".join(lines) + "\n"


STATUS_COLOURS = {
    CONFIRMED: "#c8e6c9",
    PARTLY: "#fff3c4",
    NOT_CONFIRMED: "#ffe0b2",
    CONTRADICTED: "#ffcdd2",
    UNTESTED: "#e0e0e0",
}


def ledger_html(rows: Sequence[dict], provenance: dict[str, str]) -> str:
    """The ledger as one self-contained HTML page (the report shows it inline)."""
    esc = html.escape
    counts = status_counts(rows)
    head = "".join(f"<th>{esc(c)}</th>" for c in COLUMNS)
    body = []
    for r in rows:
        colour = STATUS_COLOURS[r["status"]]
        cells = "".join(
            f'<td style="background:{colour}">{esc(r[c])}</td>'
            if c == "status"
            else f"<td>{esc(r[c])}</td>"
            for c in COLUMNS
        )
        body.append(f"<tr>{cells}</tr>")
    summary = ", ".join(f"{esc(s)}: {counts[s]}" for s in STATUSES)
    prov = "".join(f"<li>{esc(k)}: {esc(v)}</li>" for k, v in provenance.items())
    return (
        "<!DOCTYPE html><html><head><meta charset='utf-8'><title>The paper's claims</title>"
        "<style>body{font-family:sans-serif;font-size:13px}table{border-collapse:collapse}"
        "td,th{border:1px solid #999;padding:3px;vertical-align:top;text-align:left}</style>"
        f"</head><body><h1>The paper's claims, one by one</h1><p>{len(rows)} claims. "
        f"{summary}.</p><table><tr>{head}</tr>{''.join(body)}</table>"
        f"<h2>Provenance</h2><ul>{prov}</ul></body></html>\n"
    )


def write_ledger(
    rows: Sequence[dict],
    csv_path,
    md_path,
    summary_path=None,
    html_path=None,
    *,
    summary_link: str = "claims.md",
) -> None:
    """Write the ledger as CSV and Markdown (and the summary and HTML pages if asked)."""
    from ..io import provenance

    prov = provenance()
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(COLUMNS), lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    _atomic_text(csv_path, buf.getvalue())
    _atomic_text(md_path, ledger_markdown(rows, prov))
    if summary_path is not None:
        _atomic_text(summary_path, summary_markdown(rows, summary_link))
    if html_path is not None:
        _atomic_text(html_path, ledger_html(rows, prov))


# --------------------------------------------------------------------------
# small helpers the criteria share
# --------------------------------------------------------------------------


def g(value, digits: int = 3) -> str:
    """A number in ``digits`` significant digits ('nan' for NaN)."""
    value = float(value)
    return "nan" if math.isnan(value) else f"{value:.{digits}g}"


def fraction_status(hits: int, total: int, *, none: str = NOT_CONFIRMED) -> str:
    """confirmed if all of ``total``, partly if some, ``none`` if none (``total`` > 0)."""
    if hits == total:
        return CONFIRMED
    return PARTLY if hits > 0 else none


def parse_bool(text) -> bool:
    """A yes/no cell (1/0, true/false, yes/no); anything else leaves the claim untested."""
    value = str(text).strip().lower()
    if value in ("1", "1.0", "true", "yes", "y", "t"):
        return True
    if value in ("0", "0.0", "false", "no", "n", "f"):
        return False
    raise Untested(f"{text!r} is not a yes/no value")
