"""The layers' arrows point down: robot < generator < study < analysis, and inside study/ no
capability imports another's pages.

Read from the source with ``ast`` (every import, also those inside functions), so the check holds
without importing anything.
"""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
# What each layer may not import: the layers above it.
FORBIDDEN = {
    "robot": ("generator", "study", "analysis"),
    "generator": ("study", "analysis"),
    "study": ("analysis",),
}
VIEW_MODULES = ("views", "play_views", "urls")


def imports_of(path: Path) -> list[tuple[int, str]]:
    """(line, module) of every import in ``path``; ``from a import b`` gives ``a.b`` as well as ``a``."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.append((node.lineno, node.module))
            found += [(node.lineno, f"{node.module}.{alias.name}") for alias in node.names]
    return found


def modules_of(package: str) -> list[Path]:
    return sorted(p for p in (ROOT / package).rglob("*.py") if "migrations" not in p.parts)


def test_imports_parses_every_form_of_import(tmp_path):
    """The reader sees plain, from- and function-level imports (so the checks below can fail)."""
    source = tmp_path / "m.py"
    source.write_text("import study.models\nfrom generator import library\ndef f():\n    from study.lab import views\n")
    assert [m for _, m in imports_of(source)] == ["study.models", "generator", "generator.library",
                                                  "study.lab", "study.lab.views"]


@pytest.mark.parametrize("layer", sorted(FORBIDDEN))
def test_a_layer_imports_nothing_from_the_layers_above_it(layer):
    """robot/ imports neither generator/ nor study/; generator/ nothing from study/; study/ not analysis/."""
    wrong = [f"{path.relative_to(ROOT)}:{line} imports {module}"
             for path in modules_of(layer) for line, module in imports_of(path)
             if module.split(".")[0] in FORBIDDEN[layer]]
    assert not wrong, "\n".join(wrong)


def test_no_study_capability_imports_another_capabilitys_views_or_urls():
    """A sub-package of study/ (participant, experimenter, online, lab, export, wording, stimuli,
    security) may use another's logic, never its views or URL table; only study/urls.py composes them."""
    wrong = []
    for path in modules_of("study"):
        parts = path.relative_to(ROOT / "study").parts
        if len(parts) < 2 or parts[0] in ("models", "management"):
            continue
        own = parts[0]
        for line, module in imports_of(path):
            bits = module.split(".")
            if len(bits) >= 3 and bits[0] == "study" and bits[1] != own and bits[2] in VIEW_MODULES:
                wrong.append(f"{path.relative_to(ROOT)}:{line} imports {module}")
    assert not wrong, "\n".join(wrong)


def test_study_is_organised_by_capability():
    """study/ holds sub-packages and only the few modules the whole app shares (Django's app files,
    the protocol, the URL composition, the landing page, quickstart and the bots)."""
    top = sorted(p.stem for p in (ROOT / "study").glob("*.py"))
    assert len(top) <= 10, top
    packages = sorted(p.name for p in (ROOT / "study").iterdir() if (p / "__init__.py").exists())
    for capability in ("participant", "experimenter", "online", "lab", "export", "wording"):
        assert capability in packages
