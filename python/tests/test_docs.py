"""Every Python example of README.md and docs/python.md runs as it stands, and prints what the
page says it prints: each block is run alone, in a fresh interpreter in a scratch folder, and
the `# ` lines after its last statement are its expected output, line by line."""

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PAGES = [ROOT / "README.md", ROOT / "docs" / "python.md"]


def blocks():
    for page in PAGES:
        text = page.read_text()
        for k, m in enumerate(re.finditer(r"```python\n(.*?)```", text, re.S)):
            line = text[: m.start()].count("\n") + 1
            yield pytest.param(m.group(1), id=f"{page.name}:{line}")


def expected_output(code):
    """The trailing `# ` comment lines: what the block prints."""
    lines = code.rstrip("\n").splitlines()
    out = []
    while lines and lines[-1].startswith("# "):
        out.insert(0, lines.pop()[2:])
    return out


def test_the_pages_have_examples():
    assert len(list(blocks())) >= 7


@pytest.mark.parametrize("code", list(blocks()))
def test_example_runs_and_prints_what_the_page_says(code, tmp_path):
    run = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                         text=True, timeout=600, env={**os.environ, "MPLBACKEND": "Agg"})
    assert run.returncode == 0, run.stderr
    expected = expected_output(code)
    if expected:
        assert run.stdout.splitlines() == expected, run.stdout


def test_the_package_docstring_examples_run():
    import doctest

    import prsviz

    failed, tried = doctest.testmod(prsviz)
    assert tried >= 3 and failed == 0
