"""The dashboard's summary plots, drawn on the server as small SVG images (no script, no inline
style: the pages' Content-Security-Policy allows neither):

- completion over time: participants started and completed, cumulative;
- median time per part (minutes), over the participants who finished that part;
- interim means of the Part B ratings per condition (valence per v_cond, arousal per a_cond),
  over the included participants who finished Part B, shown only from ``MIN_INTERIM_N`` of them
  and labelled interim: the analysis (``python manage.py analyze``) is what counts.

Every plot is of people only: previews and bots (``Participant.kind``) are left out.
"""
from __future__ import annotations

import statistics
from collections import defaultdict
from datetime import datetime
from xml.sax.saxutils import escape

from django.db.models import Max, Min

from study import protocol
from study.models import Participant, Study, Trial

MIN_INTERIM_N = 5
PARTS = (("A", "Part A"), ("practice", "Practice"), ("B", "Part B"), ("C", "Part C"))
WIDTH, HEIGHT = 420, 220
MARGIN = {"left": 46, "right": 12, "top": 40, "bottom": 40}
COLOURS = {"started": "#8aa4bf", "completed": "#1c6b2b", "bar": "#3d6fa3", "valence": "#b0562b", "arousal": "#3d6fa3"}


def completion_times(study: Study) -> tuple[list[datetime], list[datetime]]:
    """The start times and the completion times of the study's participants, sorted."""
    rows = study.participants.real().exclude(started_at=None).values_list("started_at", "completed_at")
    started = sorted(s for s, _ in rows)
    completed = sorted(c for _, c in rows if c is not None)
    return started, completed


def part_medians(study: Study) -> dict[str, tuple[float | None, int]]:
    """Per part: (median minutes from its first trial shown to its last answer, participants),
    over the participants who answered every trial of the part."""
    people = Trial.objects.filter(participant__study=study, participant__kind=Participant.Kind.PARTICIPANT)
    spans = people.order_by().values("participant", "part").annotate(first=Min("shown_at"), last=Max("answered_at"))
    unfinished = set(people.filter(answered_at=None).values_list("participant", "part"))
    minutes = defaultdict(list)
    for row in spans:
        if (row["participant"], row["part"]) not in unfinished and row["first"] and row["last"]:
            minutes[row["part"]].append((row["last"] - row["first"]).total_seconds() / 60)
    return {part: (statistics.median(minutes[part]) if minutes[part] else None, len(minutes[part])) for part, _ in PARTS}


def interim_means(study: Study) -> dict:
    """Mean valence per v_cond and mean arousal per a_cond over the included participants who
    answered every Part B trial (people: no preview, no bot):
    ``{"n": N, "valence": {v_cond: mean}, "arousal": {a_cond: mean}}``."""
    trials = Trial.objects.filter(participant__study=study, participant__excluded=False,
                                  participant__kind=Participant.Kind.PARTICIPANT, part="B")
    unfinished = set(trials.filter(answered_at=None).values_list("participant", flat=True))
    rows = [r for r in trials.values_list("participant", "stimulus__v_cond", "stimulus__a_cond", "valence", "arousal")
            if r[0] not in unfinished]
    by_v, by_a = defaultdict(list), defaultdict(list)
    for _, v_cond, a_cond, valence, arousal in rows:
        by_v[v_cond].append(valence)
        by_a[a_cond].append(arousal)
    return {"n": len({r[0] for r in rows}),
            "valence": {v: statistics.fmean(by_v[v]) if by_v[v] else None for v in protocol.V_CONDS},
            "arousal": {a: statistics.fmean(by_a[a]) if by_a[a] else None for a in protocol.A_CONDS}}


def _svg(title: str, body: list[str], note: str = "") -> str:
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {WIDTH} {HEIGHT}" width="{WIDTH}" height="{HEIGHT}" '
             f'font-family="system-ui, sans-serif" font-size="11" role="img" aria-label="{escape(title)}">',
             f'<title>{escape(title)}</title>', f'<rect width="{WIDTH}" height="{HEIGHT}" fill="#fff"/>',
             f'<text x="{MARGIN["left"]}" y="16" font-size="12" font-weight="600">{escape(title)}</text>']
    if note:
        parts.append(f'<text x="{MARGIN["left"]}" y="31" fill="#7a4200" font-weight="600">{escape(note)}</text>')
    return "\n".join(parts + body + ["</svg>"]) + "\n"


def _message(title: str, text: str) -> str:
    return _svg(title, [f'<text x="{WIDTH / 2}" y="{HEIGHT / 2}" text-anchor="middle" fill="#5b6570">{escape(text)}</text>'])


def _plot_box() -> tuple[float, float, float, float]:
    return MARGIN["left"], MARGIN["top"], WIDTH - MARGIN["right"], HEIGHT - MARGIN["bottom"]


def _y_axis(y_max: float, ticks: list[float], fmt: str) -> list[str]:
    x0, top, x1, bottom = _plot_box()
    out = [f'<line x1="{x0}" y1="{bottom}" x2="{x1}" y2="{bottom}" stroke="#1d232a"/>']
    for t in ticks:
        y = bottom - (bottom - top) * t / y_max
        out.append(f'<line x1="{x0}" y1="{y:.1f}" x2="{x1}" y2="{y:.1f}" stroke="#dde1e6"/>')
        out.append(f'<text x="{x0 - 4}" y="{y + 4:.1f}" text-anchor="end">{format(t, fmt)}</text>')
    return out


def completion_svg(study: Study) -> str:
    """Cumulative participants started and completed over time."""
    title = "Completion over time"
    started, completed = completion_times(study)
    if not started:
        return _message(title, "No participant has started yet.")
    x0, top, x1, bottom = _plot_box()
    t0, t1 = started[0], max(started[-1], completed[-1] if completed else started[-1])
    span = max((t1 - t0).total_seconds(), 1.0)
    n_max = len(started)
    step = max(1, -(-n_max // 5))
    body = _y_axis(n_max, list(range(0, n_max + 1, step)), "d")

    def steps(times: list[datetime]) -> str:
        points, count = [(x0, bottom)], 0
        for t in times:
            x = x0 + (x1 - x0) * (t - t0).total_seconds() / span
            points.append((x, bottom - (bottom - top) * count / n_max))
            count += 1
            points.append((x, bottom - (bottom - top) * count / n_max))
        points.append((x1, points[-1][1]))
        return " ".join(f"{x:.1f},{y:.1f}" for x, y in points)
    for name, times in (("started", started), ("completed", completed)):
        body.append(f'<polyline points="{steps(times)}" fill="none" stroke="{COLOURS[name]}" stroke-width="2"/>')
    fmt = "%H:%M" if span < 86400 else "%m-%d %H:%M"
    body += [f'<text x="{x0}" y="{bottom + 14}">{t0:{fmt}} UTC</text>',
             f'<text x="{x1}" y="{bottom + 14}" text-anchor="end">{t1:{fmt}}</text>',
             f'<text x="{x0}" y="{HEIGHT - 8}" fill="{COLOURS["started"]}">— started ({len(started)})</text>',
             f'<text x="{x0 + 120}" y="{HEIGHT - 8}" fill="{COLOURS["completed"]}">— completed ({len(completed)})</text>']
    return _svg(title, body)


def _bars(groups: list[tuple[str, float | None, str]], y_max: float, ticks: list[float], fmt: str, value_fmt: str,
          colour_of=lambda label: COLOURS["bar"]) -> list[str]:
    x0, top, x1, bottom = _plot_box()
    body = _y_axis(y_max, ticks, fmt)
    width = (x1 - x0) / len(groups)
    for i, (label, value, caption) in enumerate(groups):
        cx = x0 + width * (i + 0.5)
        if value is not None:
            h = (bottom - top) * min(value, y_max) / y_max
            body.append(f'<rect x="{cx - width * 0.3:.1f}" y="{bottom - h:.1f}" width="{width * 0.6:.1f}" '
                        f'height="{h:.1f}" fill="{colour_of(label)}"/>')
            body.append(f'<text x="{cx:.1f}" y="{bottom - h - 3:.1f}" text-anchor="middle">{format(value, value_fmt)}</text>')
        body.append(f'<text x="{cx:.1f}" y="{bottom + 14}" text-anchor="middle">{escape(label)}</text>')
        body.append(f'<text x="{cx:.1f}" y="{bottom + 27}" text-anchor="middle" fill="#5b6570">{escape(caption)}</text>')
    return body


def part_times_svg(study: Study) -> str:
    """Median minutes per part, with the number of participants behind each."""
    title = "Median time per part (minutes)"
    medians = part_medians(study)
    if not any(n for _, n in medians.values()):
        return _message(title, "No participant has finished a part yet.")
    top_value = max(m for m, n in medians.values() if n)
    y_max = max(1.0, top_value * 1.15)
    step = max(1, round(y_max / 4))
    groups = [(name, medians[part][0], f"n = {medians[part][1]}") for part, name in PARTS]
    return _svg(title, _bars(groups, y_max, [float(t) for t in range(0, int(y_max) + 1, step)], ".0f", ".1f"))


def interim_svg(study: Study) -> str:
    """Mean valence per v_cond and mean arousal per a_cond, from ``MIN_INTERIM_N`` participants on."""
    means = interim_means(study)
    title = "Interim mean ratings per condition (0-1)"
    if means["n"] < MIN_INTERIM_N:
        return _message(title, f"Shown from {MIN_INTERIM_N} participants who finished Part B "
                               f"({means['n']} so far).")
    groups = ([(v, means["valence"][v], "valence") for v in protocol.V_CONDS]
              + [(a, means["arousal"][a], "arousal") for a in protocol.A_CONDS])
    body = _bars(groups, 1.0, [0.0, 0.25, 0.5, 0.75, 1.0], ".2f", ".2f",
                 colour_of=lambda label: COLOURS["valence"] if label in protocol.V_CONDS else COLOURS["arousal"])
    return _svg(title, body, note=f"INTERIM, N = {means['n']}: not the analysis")


PLOTS = {"completion": completion_svg, "part-times": part_times_svg, "interim": interim_svg}
