"""The README's "Five lines" example runs and prints what the README says it prints.

The README is the first thing a new user runs; its printed figures had gone stale once
(the nominal line changed and the text did not). This runs the code block as written,
from the repository root, and compares its output with the sentence that follows it.
"""

from __future__ import annotations

import contextlib
import io
import os
import re
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def _five_lines():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("## Five lines", 1)[1]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    printed = re.search(r"This prints `([^`]*)`", section).group(1)
    return code, printed


def test_the_five_lines_print_what_the_readme_says():
    code, printed = _five_lines()
    out = io.StringIO()
    cwd = os.getcwd()
    os.chdir(ROOT)  # the example's config path is relative to the checkout
    try:
        with contextlib.redirect_stdout(out):
            exec(compile(code, "README.md", "exec"), {})
    finally:
        os.chdir(cwd)
        plt.close("all")
    words = out.getvalue().split()
    expected = printed.split()
    assert len(words) == len(expected) == 5
    # four speeds [m/s] rounded to the README's four decimals, then res.ok
    for got, want in zip(words[:4], expected[:4], strict=True):
        assert f"{float(got):.4f}" == want, (words, expected)
    assert words[4] == expected[4] == "True"
