"""The study's report, as Markdown and as a self-contained HTML page."""

from __future__ import annotations

import html
import math
import re
from pathlib import Path

from .claims import NOT_REPRODUCED, PARTLY, REPRODUCED, Claim

ERRATA = (
    "Eq. (1), line 2: `+ c12 (dy1 - dy2)`; a damper opposes relative motion: `- c12 (...)`.",
    "Eq. (1), line 6: `+ k23 (y3 - y2)` makes the stiffness negative and y3 grow without bound; Eq. (2) has the "
    "consistent sign.",
    "Eq. (1), lines 3 and 4 use c12 where c23 belongs (equal values in Table 1).",
    "Eq. (2), line 1: `- mu1 c12 dy2`; the consistent term is `+ mu1 c12 dy2`.",
    "Eq. (2), line 5: `- mu2 k23 y3 + mu2 k23 y2` has the opposite sign of the damping beside it; consistent: "
    "`+ mu2 k23 y3 - mu2 k23 y2`.",
    "Eqs. (3)-(7): the matrix form (3x3 mass beside 6x6 damping and stiffness, no friction coupling) is not the "
    "system; read as notation.",
    "Table 1: labels `m1, m2 = 0.135, m3 = 8.33` (read: pads 0.135 kg, disc 8.33 kg), `k1, k2, k2x, k2y`, and the "
    "unit N/m of c12, c23 (N s/m); the text's `v_m = 0.35` is mu_m, and v_m = 90 km/h.",
    "Section 3.4 says 'brake pad support stiffness' where the study varies the disc's.",
)


def _fmt(x, unit: str = "") -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "n/a"
    return f"{x:.4g}{(' ' + unit) if unit else ''}"


def _figure_files(study, claim: Claim) -> list[Path]:
    """The figures a claim is about: those it names in ``images``, else the paper's
    figures whose numbers ``claim.figures`` lists ("Figs. 6, 7")."""
    pngs = [p for p in study.files if p.suffix == ".png"]
    if claim.images:
        return [p for p in pngs if p.name in claim.images]
    numbers = {int(n) for n in re.findall(r"\d+", claim.figures)}
    return sorted(p for p in pngs if (m := re.match(r"fig(\d\d)_", p.name)) and int(m.group(1)) in numbers)


def _reading_rows(study):
    """(claim, [(reading, check)], changes) for the table of other readings."""
    if not study.readings:
        return []
    rows = []
    for claim, by_reading in study.readings["table"].items():
        default = by_reading["model_md"].passed
        rows.append((claim, list(by_reading.items()), any(c.passed != default for c in by_reading.values())))
    return rows


def _readings_markdown(study) -> list[str]:
    rows = _reading_rows(study)
    if not rows:
        return []
    readings = study.readings["readings"]
    lines = ["## Where another reading would change the verdict", "",
             "The same checks as above, measured under each reading of the paper's ambiguities "
             f"(numbers from `{study.readings['file']}`):", ""]  # fmt: skip
    lines += [f"- `{r.key}`: {r.description}" for r in readings]
    lines += ["", "| claim | " + " | ".join(r.key for r in readings) + " | verdict changes? |",
              "|---|" + "---|" * (len(readings) + 1)]  # fmt: skip
    for claim, checks, changes in rows:
        cells = [f"{_fmt(c.measured, c.unit)} ({'pass' if c.passed else 'fail'})" for _, c in checks]
        lines.append(f"| {claim} | " + " | ".join(cells) + f" | {'**yes**' if changes else 'no'} |")
    return lines + [""]


def _counted(counts: dict[str, int]) -> str:
    return ", ".join(f"{k} {n}" for k, n in counts.items())


AUTO_HEAD = ("figure", "values", "sgn (the figure)", "auto", "motion under auto", "period under auto",
             "largest exponent, sgn", "largest exponent, auto", "where they differ", "file")  # fmt: skip


def _auto_rows(study) -> list[tuple[str, ...]]:
    """One row per comparison of :mod:`.auto`: the regimes under both treatments at the same values."""
    if not study.auto:
        return []
    rows = []
    for c in study.auto["diagrams"] + [study.auto["beyond"]]:
        period = "none" if c.period_ms is None else f"{c.period_ms[0]:.4f} ... {c.period_ms[1]:.4f} ms"
        rows.append((c.figure, str(c.points), _counted(c.sgn), _counted(c.auto), _counted(c.motion), period,
                     *(f"{lo:.3g} ... {hi:.3g} 1/s" for lo, hi in (c.lyapunov_sgn, c.lyapunov)),
                     "; ".join(c.differ) or "nowhere", c.file))
    return rows


def _auto_single_rows(study) -> list[tuple[str, ...]]:
    if not study.auto:
        return []
    return [(f"Figs. {', '.join(map(str, r['figures']))} ({r['case']})", f"{r['stick_sgn']:.4g}",
             f"{r['stick_auto']:.4g}", f"{r['min_vr1_sgn']:.4g} m/s", f"{r['min_vr1_auto']:.4g} m/s")
            for r in study.auto["single"]]  # fmt: skip


AUTO_SINGLE_HEAD = ("run", "pad 1 sticks, sgn", "pad 1 sticks, auto", "smallest vr1, sgn", "smallest vr1, auto")

AUTO_TEXT = (
    "The figures keep the paper's fixed-step `sgn`; the package's default treatment `auto` (RK4 whose pads "
    "stick and slip, each switch located inside the step, exponents with saltation jumps) runs the same "
    "values on a coarser grid ({grid}). Where no pad reaches zero sliding speed the two take the same steps. "
    "Where a pad sticks, the fixed-step `sgn` law chatters through the stick phase (a velocity jump of about "
    "N mu_s dt / m1 a step) and `auto` holds the pad; the last row, above the paper's pressures at 10 km/h, "
    "is such a place."
)


def _auto_summary(study) -> str:
    comparisons = study.auto["diagrams"] + [study.auto["beyond"]]
    differ = sum(len(c.differ) for c in comparisons)
    inside = sum(len(c.differ) for c in study.auto["diagrams"])
    points = sum(c.points for c in comparisons)
    return (f"The regime differs at {differ} of the {points} values compared, {inside} of them inside the paper's "
            "ranges.")


def _auto_grid(study) -> str:
    from .auto import AUTO_POINTS

    n = AUTO_POINTS // (2 if study.quick else 1)
    return f"{n} values of each bifurcation diagram, {n} x 2 of each Lyapunov diagram"


def _auto_markdown(study) -> list[str]:
    rows = _auto_rows(study)
    if not rows:
        return []
    lines = ["## The `auto` treatment beside the paper's `sgn`", "", AUTO_TEXT.format(grid=_auto_grid(study)), "",
             _auto_summary(study), ""]
    lines += ["| " + " | ".join(AUTO_HEAD) + " |", "|" + "---|" * len(AUTO_HEAD)]
    lines += ["| " + " | ".join(r[:-1]) + f" | `{r[-1]}` |" for r in rows]
    lines += ["", f"Stick claims of the single runs (fraction of the run with |vr1| < 1 mm/s, from "
              f"`{study.auto['single_file']}`):", "", "| " + " | ".join(AUTO_SINGLE_HEAD) + " |",
              "|" + "---|" * len(AUTO_SINGLE_HEAD)]  # fmt: skip
    lines += ["| " + " | ".join(r) + " |" for r in _auto_single_rows(study)]
    return lines + [""]


def _auto_html(study) -> str:
    rows = _auto_rows(study)
    if not rows:
        return ""
    e = html.escape

    def table(head, body):
        return ("<table><tr>" + "".join(f"<th>{e(h)}</th>" for h in head) + "</tr>"
                + "".join("<tr>" + "".join(f"<td>{e(x)}</td>" for x in r) + "</tr>" for r in body) + "</table>")

    text = AUTO_TEXT.format(grid=_auto_grid(study))
    return (f"<h2 id='auto'>The auto treatment beside the paper's sgn</h2><p>{e(text)}</p>"
            f"<p>{e(_auto_summary(study))}</p>{table(AUTO_HEAD, rows)}"
            f"<p>Stick claims of the single runs (from <code>{e(study.auto['single_file'])}</code>):</p>"
            f"{table(AUTO_SINGLE_HEAD, _auto_single_rows(study))}")  # fmt: skip


def _markdown(study) -> str:
    counts = {v: sum(c.verdict == v for c in study.claims) for v in (REPRODUCED, PARTLY, NOT_REPRODUCED)}
    lines = [
        "# The paper, reproduced: what the model really does",
        "",
        "Model: the consistent 6-DOF equations of docs/model.md, Table 1 as read there, `sgn` friction law, "
        f"RK4 with dt = 1e-5 s, runs of {study.duration:g} s from rest{' (quick mode)' if study.quick else ''}; "
        "the verdict of the package's default treatment `auto` beside them at the end.",
        "Each verdict follows from the checks beside it: `reproduced` when all pass, `partly` when some do, "
        "`not reproduced` when none does. Every number is read from the data file the row names.",
        "",
        f"**{counts[REPRODUCED]} reproduced, {counts[PARTLY]} partly, {counts[NOT_REPRODUCED]} not reproduced** "
        f"of {len(study.claims)} claims.",
        "",
        "| claim | figure | the paper says | measured | criterion | verdict |",
        "|---|---|---|---|---|---|",
    ]
    for c in study.claims:
        measured = "<br>".join(f"{k.quantity}: {_fmt(k.measured, k.unit)} ({'pass' if k.passed else 'fail'}; "
                               f"`{k.source}`)" for k in c.checks)  # fmt: skip
        criteria = "<br>".join(k.criterion for k in c.checks)
        lines.append(f"| {c.key} | {c.figures} | {c.paper} | {measured} | {criteria} | **{c.verdict}** |")
    lines += ["", "## Claim by claim", ""]
    for c in study.claims:
        lines += [f"### {c.key} ({c.figures}): {c.verdict}", "", f"*The paper:* {c.paper}", ""]
        for k in c.checks:
            lines.append(f"- {k.quantity} = {_fmt(k.measured, k.unit)}, required {k.criterion}: "
                         f"{'pass' if k.passed else 'fail'} (from `{k.source}`)")  # fmt: skip
        lines += ["", f"*Reading:* {c.reading}."]
        if c.alternative:
            lines.append(f"*Another reading:* {c.alternative}")
        for fig in _figure_files(study, c):
            lines.append(f"\n![{fig.stem}]({fig.name})")
        lines.append("")
    lines += _readings_markdown(study)
    lines += _auto_markdown(study)
    lines += ["## Errata of the printed equations and tables", ""] + [f"{i}. {e}" for i, e in enumerate(ERRATA, 1)]
    lines += ["", "## Files", ""] + [f"- `{p.name}`" for p in study.files]
    return "\n".join(lines) + "\n"


_STYLE = """body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;font-size:.9em}td,th{border:1px solid #ccc;padding:.3em .5em;vertical-align:top}
.reproduced{background:#d9f2d9}.partly{background:#fff2cc}.not-reproduced{background:#f8d7da}
img{max-width:100%;border:1px solid #eee}code{font-size:.9em}"""


def _html(study) -> str:
    e = html.escape
    rows = []
    for c in study.claims:
        measured = "<br>".join(f"{e(k.quantity)}: {e(_fmt(k.measured, k.unit))} ({'pass' if k.passed else 'fail'}; "
                               f"<code>{e(k.source)}</code>)" for k in c.checks)  # fmt: skip
        criteria = "<br>".join(e(k.criterion) for k in c.checks)
        cls = c.verdict.replace(" ", "-")
        rows.append(f"<tr class='{cls}' id='{c.key}'><td>{e(c.key)}</td><td>{e(c.figures)}</td><td>{e(c.paper)}</td>"
                    f"<td>{measured}</td><td>{criteria}</td><td><b>{e(c.verdict)}</b></td></tr>")  # fmt: skip
    sections = []
    for c in study.claims:
        figs = "".join(f"<figure><img src='{e(p.name)}' alt='{e(p.stem)}'><figcaption>{e(p.name)}</figcaption>"
                       "</figure>" for p in _figure_files(study, c))  # fmt: skip
        alt = f"<p><i>Another reading:</i> {e(c.alternative)}</p>" if c.alternative else ""
        sections.append(f"<h3>{e(c.key)} ({e(c.figures)}): {e(c.verdict)}</h3><p><i>The paper:</i> {e(c.paper)}</p>"
                        f"<p><i>Reading:</i> {e(c.reading)}.</p>{alt}{figs}")  # fmt: skip
    errata = "".join(f"<li>{e(x)}</li>" for x in ERRATA)
    readings = ""
    if study.readings:
        heads = "".join(f"<th>{e(r.key)}</th>" for r in study.readings["readings"])
        body = "".join(
            f"<tr><td>{e(claim)}</td>"
            + "".join(f"<td>{e(_fmt(c.measured, c.unit))} ({'pass' if c.passed else 'fail'})</td>" for _, c in checks)
            + f"<td>{'<b>yes</b>' if changes else 'no'}</td></tr>"
            for claim, checks, changes in _reading_rows(study)
        )
        notes = "".join(f"<li><code>{e(r.key)}</code>: {e(r.description)}</li>" for r in study.readings["readings"])
        readings = (f"<h2>Where another reading would change the verdict</h2><ul>{notes}</ul><table><tr><th>claim</th>"
                    f"{heads}<th>verdict changes?</th></tr>{body}</table>")  # fmt: skip
    return (
        "<!doctype html><html><head><meta charset='utf-8'><title>brakevib: the paper reproduced</title>"
        f"<style>{_STYLE}</style></head><body><h1>The paper, reproduced: what the model really does</h1>"
        f"<p>Runs of {study.duration:g} s from rest, RK4 dt = 1e-5 s, consistent equations, Table 1 as read in "
        "docs/model.md. Verdicts follow from the checks: all pass = reproduced, some = partly, none = not "
        "reproduced.</p><table><tr><th>claim</th><th>figure</th><th>the paper says</th><th>measured</th>"
        f"<th>criterion</th><th>verdict</th></tr>{''.join(rows)}</table><h2>Claim by claim</h2>{''.join(sections)}"
        f"{readings}{_auto_html(study)}<h2>Errata of the printed equations and tables</h2><ol>{errata}</ol>"
        "</body></html>\n"
    )


def write_report(study) -> list[Path]:
    """Write ``report.md`` and ``report.html`` into the study folder."""
    md = study.out / "report.md"
    md.write_text(_markdown(study))
    page = study.out / "report.html"
    page.write_text(_html(study))
    return [md, page]
