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


def test_every_python_block_runs_in_order_as_a_new_user_pastes_them():
    # a new user's report: a block rebound `ship` to CyberShip II, and every later block
    # (written for the container ship) failed. Run them all, in order, in one namespace
    import pytest

    for extra in ("control", "casadi", "gymnasium"):
        pytest.importorskip(extra)
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert len(blocks) >= 8
    namespace: dict = {}
    cwd = os.getcwd()
    os.chdir(ROOT)
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            for i, block in enumerate(blocks):
                exec(compile(block, f"README.md, python block {i}", "exec"), namespace)
    finally:
        os.chdir(cwd)
        plt.close("all")
    # and the gymnasium block's claim: the step's speed is inside its bounds
    info, obs = namespace["info"], namespace["obs"]
    assert info["speed_lower"] <= obs[0] <= info["speed_upper"]
