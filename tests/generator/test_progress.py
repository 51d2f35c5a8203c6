"""Progress of long work (generator.progress): tqdm on a terminal, whole lines elsewhere."""
from __future__ import annotations

import io

from tqdm import tqdm

from generator.progress import LineProgress, progress_bar


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_off_a_terminal_iterating_writes_a_few_whole_lines_not_a_redrawn_bar():
    """252 steps into a file give a start line, one line per tenth and an end line: no carriage
    return, at most 11 lines, the last with the count and the time."""
    out = io.StringIO()
    assert list(progress_bar(range(252), desc="importing stimuli", unit="animation", file=out)) == list(range(252))
    text = out.getvalue()
    lines = text.splitlines()
    assert "\r" not in text and 3 <= len(lines) <= 11
    assert lines[0] == "importing stimuli: started"
    assert lines[1] == "importing stimuli: 26/252 animation (10 %)"
    assert lines[-1].startswith("importing stimuli: 252 animation in ") and lines[-1].endswith(" s")


def test_off_a_terminal_updates_of_bytes_are_lines_too():
    """The download's form (a ``with`` block and ``update(n)`` of bytes) writes lines with sizes."""
    out = io.StringIO()
    with progress_bar(total=4_000_000, unit="B", unit_scale=True, desc="REBL-Pepper", file=out) as bar:
        for _ in range(40):
            bar.update(100_000)
    lines = out.getvalue().splitlines()
    assert lines[1] == "REBL-Pepper: 400.0k/4.0M B (10 %)"
    assert lines[-1].startswith("REBL-Pepper: 4.0M B in ") and len(lines) <= 11


def test_on_a_terminal_it_is_tqdm_and_disabled_it_writes_nothing():
    """A terminal gets tqdm's own bar; ``disable=True`` writes nothing anywhere."""
    assert isinstance(progress_bar(range(3), desc="x", file=Terminal()), tqdm)
    out = io.StringIO()
    assert list(progress_bar(range(3), desc="x", file=out, disable=True)) == [0, 1, 2]
    assert out.getvalue() == ""
    assert isinstance(progress_bar(range(3), desc="x", file=io.StringIO()), LineProgress)
