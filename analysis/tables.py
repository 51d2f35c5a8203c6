"""Tables for the report: one ``Table`` of already-formatted cells, written four ways.

Cells are strings formatted from the numbers in ``results.json`` (``fmt_*`` below), so the CSV
carries the full-precision values (``raw`` rows) and Markdown, HTML and LaTeX show the same
rounded strings. LaTeX follows the paper's tables: booktabs rules, a caption and label, the
note under the table in small italics.
"""
from __future__ import annotations

import csv
import html
import io
import math
from dataclasses import dataclass, field


def fmt_num(x: float | None, digits: int = 2) -> str:
    """A number at ``digits`` decimals; an em dash for missing."""
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "—"
    return f"{x:.{digits}f}"


def fmt_p(p: float | None) -> str:
    """A p value APA style: three decimals without the leading zero (``.039``), ``< .001``
    below and ``> .999`` above (a p value is never 0 or 1); an em dash for missing."""
    if p is None or (isinstance(p, float) and math.isnan(p)):
        return "—"
    if p < 0.001:
        return "< .001"
    if p >= 0.9995:
        return "> .999"
    return f"{p:.3f}".removeprefix("0")


def apa_p(p: float | None) -> str:
    """``p = .039``, ``p < .001``, ``p > .999``: a p value in running text, APA style."""
    text = fmt_p(p)
    return "p " + (text if text[0] in "<>" else "= " + text)


def stars(p: float | None) -> str:
    """R's significance codes: *** < .001, ** < .01, * < .05."""
    if p is None:
        return ""
    return "***" if p < 0.001 else "**" if p < 0.01 else "*" if p < 0.05 else ""


@dataclass
class Table:
    """A titled table: ``header`` names, ``rows`` of display strings, ``raw`` rows of the
    underlying values (same length as ``rows``; what the CSV holds)."""

    name: str            # file stem: tables/{name}.csv, .tex
    title: str
    header: list[str]
    rows: list[list[str]]
    raw: list[dict] = field(default_factory=list)
    note: str = ""
    align: str = ""      # LaTeX column spec; default all left, as the paper

    def to_csv(self) -> str:
        """Full-precision values (``raw``) when there are any, else the display strings."""
        buf = io.StringIO()
        if self.raw:
            keys = list(dict.fromkeys(k for r in self.raw for k in r))
            w = csv.DictWriter(buf, fieldnames=keys, lineterminator="\n")
            w.writeheader()
            for r in self.raw:
                w.writerow({k: ("" if r.get(k) is None else repr(r[k]) if isinstance(r.get(k), float)
                                else r.get(k)) for k in keys})
        else:
            w = csv.writer(buf, lineterminator="\n")
            w.writerow(self.header)
            w.writerows(self.rows)
        return buf.getvalue()

    def to_markdown(self) -> str:
        def esc(s: str) -> str:
            return s.replace("|", "\\|")
        lines = [f"**{self.title}**", "", "| " + " | ".join(map(esc, self.header)) + " |",
                 "|" + "|".join("---" for _ in self.header) + "|"]
        lines += ["| " + " | ".join(map(esc, r)) + " |" for r in self.rows]
        if self.note:
            lines += ["", f"*{self.note}*"]
        return "\n".join(lines) + "\n"

    def to_html(self) -> str:
        head = "".join(f"<th>{html.escape(h)}</th>" for h in self.header)
        body = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>"
                       for r in self.rows)
        note = f'<p class="note">{html.escape(self.note)}</p>' if self.note else ""
        return (f'<figure class="table" id="{self.name}"><figcaption>{html.escape(self.title)}'
                f"</figcaption><table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"
                f"{note}</figure>")

    def to_latex(self) -> str:
        """A booktabs table like the paper's (needs ``\\usepackage{booktabs}``)."""
        spec = self.align or " ".join("l" for _ in self.header)
        lines = ["\\begin{table}[htbp]", f"\\caption{{{_tex(self.title)}}}", "\\centering",
                 f"\\label{{table:{self.name}}}", f"\\begin{{tabular}}{{{spec}}}", "\\toprule",
                 " & ".join(_tex(h) for h in self.header) + " \\\\", "\\midrule"]
        grouped = any(r and r[0] == "" for r in self.rows)  # continuation rows: rule between groups
        for k, r in enumerate(self.rows):
            if grouped and k > 0 and r and r[0] != "":
                lines.append("\\midrule")
            lines.append(" & ".join(_tex(c) for c in r) + " \\\\")
        lines += ["\\bottomrule", "\\end{tabular}"]
        if self.note:
            lines += ["\\vspace{1ex}", "",
                      f"{{\\raggedright \\textit{{\\small Note: {_tex(self.note)}}} \\par}}"]
        lines.append("\\end{table}")
        return "\n".join(lines) + "\n"


_TEX = {"\\": "\\textbackslash{}", "&": "\\&", "%": "\\%", "$": "\\$", "#": "\\#", "_": "\\_",
        "{": "\\{", "}": "\\}", "~": "\\textasciitilde{}", "^": "\\textasciicircum{}"}
_UNICODE_TEX = {"—": "---", "–": "--", "η": "$\\eta$", "²": "$^2$", "≤": "$\\leq$", "≥": "$\\geq$",
                "ε": "$\\epsilon$", "α": "$\\alpha$", "χ": "$\\chi$", "×": "$\\times$", "−": "-"}


def _tex(s: str) -> str:
    out = "".join(_TEX.get(ch, ch) for ch in str(s))
    for u, t in _UNICODE_TEX.items():
        out = out.replace(u, t)
    # significance stars as superscripts, like the paper's $0.039^{*}$
    for st in ("***", "**", "*"):
        if out.endswith(st) and not out.endswith("\\" + st):
            out = out[: -len(st)] + f"$^{{{st}}}$"
            break
    return out.replace("<", "$<$")
