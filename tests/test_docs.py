"""The README and the manual in docs/: the Python API example runs as printed, every relative
link points at a file that exists, and every generated example block is well formed."""

import re
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def test_the_readme_python_api_example_runs_and_balances_power(monkeypatch):
    """The README's Python API block, run as printed (its imports are the public paths): its
    last line is the power balance of the response, ~0 against the input power."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text[text.index("## Python API"):]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    monkeypatch.chdir(ROOT)
    lines = code.rstrip().splitlines()
    scope: dict = {}
    exec("\n".join(lines[:-1]), scope)  # noqa: S102 (the README's own example)
    residual = eval(lines[-1].split("#")[0], scope)  # noqa: S307
    assert scope["f"].size == 304  # the README's comment: "304 values, Hz"
    assert np.max(np.abs(residual)) <= 1e-9 * np.max(np.abs(scope["r"].input_power_w))


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_relative_links_point_at_files(page):
    text = page.read_text(encoding="utf-8")
    links = re.findall(r"\]\((?!https?://|#)([^)\s]+)\)", text)
    missing = [link for link in links if not (page.parent / link.split("#")[0]).exists()]
    assert not missing, missing


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_generated_examples_are_closed_and_show_their_command(page):
    """Each ``<!-- example: CMD -->`` block (scripts/update_readme_examples.py) is closed and
    holds a text block that starts with ``$ CMD`` (the command before any filter)."""
    text = page.read_text(encoding="utf-8")
    assert text.count("<!-- example: ") == text.count("<!-- /example -->")
    for m in re.finditer(r"<!-- example: (.+?) -->\n(.*?)<!-- /example -->", text, re.S):
        first = m.group(1).partition(" | ")[0]
        assert m.group(2).startswith(f"```text\n$ {first}\n"), first
