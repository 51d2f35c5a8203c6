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
import re
from dataclasses import dataclass, field
from functools import lru_cache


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
        """A booktabs ``longtable`` like the paper's tables (needs ``\\usepackage{booktabs,
        longtable,array}``): it breaks across pages, repeating its header, so no table is taller
        than a page; columns that would not fit the text width become ragged-right p-columns
        sized from their contents, in the largest of ``\\small``, ``\\footnotesize`` and
        ``\\scriptsize`` that fits (see :func:`latex_layout`)."""
        size, spec, sep = latex_layout(self.header, self.rows)
        n = len(self.header)
        head = " & ".join(_tex(h) for h in self.header) + " \\\\"
        lines = [f"% {self.title}: needs \\usepackage{{booktabs,longtable,array}}",
                 "\\begingroup", f"\\{size}", "\\setlength{\\tabcolsep}{%gpt}" % sep,
                 f"\\begin{{longtable}}{{{spec}}}",
                 f"\\caption{{{_tex(self.title)}}}\\label{{table:{self.name}}}\\\\",
                 "\\toprule", head, "\\midrule", "\\endfirsthead",
                 f"\\multicolumn{{{n}}}{{l}}{{\\textit{{(continued)}}}}\\\\",
                 "\\toprule", head, "\\midrule", "\\endhead",
                 "\\midrule", f"\\multicolumn{{{n}}}{{r}}{{\\textit{{(continued)}}}}\\\\",
                 "\\endfoot", "\\bottomrule", "\\endlastfoot"]
        grouped = any(r and r[0] == "" for r in self.rows)  # continuation rows: rule between groups
        for k, r in enumerate(self.rows):
            if grouped and k > 0 and r and r[0] != "":
                lines.append("\\midrule")
            lines.append(" & ".join(_tex(c) for c in r) + " \\\\")
        lines.append("\\end{longtable}")
        if self.note:
            lines += [f"{{\\raggedright \\textit{{Note: {_tex(self.note)}}} \\par}}"]
        lines.append("\\endgroup")
        return "\n".join(lines) + "\n"


# The layout's page: LaTeX's default article (10 pt: \textwidth = 345 pt). Text widths are
# measured with the metrics of Computer Modern (matplotlib ships cmr10), at each size's points.
TEXTWIDTH_PT = 345.0
TABCOLSEP_PT = 3.0
SIZES_PT = {"small": 9.0, "footnotesize": 8.0, "scriptsize": 7.0}
# Computer Modern's smaller design sizes are wider than cmr10 scaled down (cmr9, cmr8, cmr7)
OPTICAL = {9.0: 1.055, 8.0: 1.09, 7.0: 1.17}   # TeX (T1) over cmr10 scaled, measured
OVERSAMPLE = 16
L_MARGIN_PT = 6.0   # a table of plain l columns must fit with this to spare (its widths add up)
SLACK_PT = 3.0      # per cell: rounding of the metrics, T1 versus OT1 glyphs
_BREAKS = re.compile(r"(?<=_)|\s+")   # where a cell may wrap: spaces, after an underscore


@lru_cache(maxsize=4)
def _font(size_pt: float):
    from pathlib import Path

    import matplotlib
    from matplotlib.ft2font import FT2Font
    font = FT2Font(str(Path(matplotlib.get_data_path()) / "fonts" / "ttf" / "cmr10.ttf"))
    font.set_size(size_pt, 72 * OVERSAMPLE)   # hinting rounds advances to pixels: use small ones
    return font


@lru_cache(maxsize=65536)
def text_width_pt(text: str, size_pt: float) -> float:
    """The width of ``text`` set in Computer Modern at ``size_pt`` points (glyphs cmr10 lacks,
    such as Greek, count as an em)."""
    font = _font(size_pt)
    text = text.replace("_", "n")          # T1's underscore is about as wide as an n
    known = "".join(ch if font.get_char_index(ord(ch)) else "" for ch in text)
    missing = len(text) - len(known)
    font.set_text(known, 0.0)
    return (font.get_width_height()[0] / 64.0 / OVERSAMPLE + missing * size_pt) * OPTICAL.get(size_pt, 1.0)


def latex_layout(header: list[str], rows: list[list[str]]) -> tuple[str, str, float]:
    """``(font size, column spec, \\tabcolsep in pt)`` for a table on a default article page: plain ``l`` columns
    when the widest cells fit at ``\\small``; otherwise, at the largest size where each column's
    longest unbreakable word fits, p-columns whose widths are that word plus a share of the
    room left in proportion to how much wider the column's widest cell is."""
    cols = list(zip(*([header] + [r for r in rows if len(r) == len(header)])))
    for size, pt in SIZES_PT.items():
        sep = TABCOLSEP_PT if size != "scriptsize" else TABCOLSEP_PT - 1   # the last resort: closer columns
        seps = 2 * sep * len(cols)
        room = TEXTWIDTH_PT - seps
        longest = [max(text_width_pt(str(c), pt) for c in col) + SLACK_PT for col in cols]
        words = [max((text_width_pt(w, pt) for c in col for w in _BREAKS.split(str(c)) if w), default=pt) + SLACK_PT
                 for col in cols]
        if size == "small" and sum(longest) <= room - L_MARGIN_PT:
            return size, " ".join("l" for _ in cols), sep
        if sum(words) <= room or size == "scriptsize":
            break
    extra = [max(0.0, lo - w) for lo, w in zip(longest, words)]
    spare = max(0.0, room - sum(words))
    widths = [w + (spare * e / sum(extra) if sum(extra) else spare / len(cols)) for w, e in zip(words, extra)]
    total = sum(widths)
    spec = " ".join(f">{{\\raggedright\\arraybackslash}}p{{{w / total:.4f}\\dimexpr\\linewidth-{seps:g}pt\\relax}}"
                    for w in widths)
    return size, spec, sep


_TEX = {"\\": "\\textbackslash{}", "&": "\\&", "%": "\\%", "$": "\\$", "#": "\\#", "_": "\\_",
        "{": "\\{", "}": "\\}", "~": "$\\sim$", "^": "\\textasciicircum{}", ">": "$>$"}
_UNICODE_TEX = {"η²G": "$\\eta^2_G$", "—": "---", "–": "--", "η": "$\\eta$", "²": "$^2$", "≤": "$\\leq$", "≥": "$\\geq$",
                "ε": "$\\epsilon$", "α": "$\\alpha$", "χ": "$\\chi$", "×": "$\\times$", "−": "-"}


def _tex(s: str) -> str:
    out = "".join(_TEX.get(ch, ch) for ch in str(s)).replace("\\_", "\\_\\allowbreak{}")
    for u, t in _UNICODE_TEX.items():
        out = out.replace(u, t)
    # significance stars as superscripts, like the paper's $0.039^{*}$
    for st in ("***", "**", "*"):
        if out.endswith(st) and not out.endswith("\\" + st):
            out = out[: -len(st)] + f"$^{{{st}}}$"
            break
    return out.replace("<", "$<$")
