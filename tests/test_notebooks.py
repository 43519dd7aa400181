"""Every notebook in ``notebooks/`` runs from top to bottom without an error.

As python-control does for its examples: each ``notebooks/*.ipynb`` is executed with
:mod:`nbclient` in a fresh ``python3`` kernel (ipykernel, from the ``test`` extra), with
``notebooks/`` as the working folder and ``MPLBACKEND=Agg``. A notebook added later is
picked up by the glob. Notebooks are committed with their outputs, executed top to
bottom (``docs/run_notebooks.py``), which is checked too.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat", reason="install the test extra: pip install -e .[test]")
nbclient = pytest.importorskip("nbclient", reason="install the test extra: pip install -e .[test]")

# each notebook starts a kernel: deselect with -m "not slow" for the fast subset
pytestmark = pytest.mark.slow

NOTEBOOK_DIR = Path(__file__).resolve().parents[1] / "notebooks"
NOTEBOOKS = sorted(NOTEBOOK_DIR.glob("*.ipynb"))
KERNEL = "python3"
# [s] per cell: a hung kernel fails instead of stalling CI. Speed is not asserted here
# (a timed test fails on a busy machine, not on a slow notebook); each notebook is
# meant to run in well under 60 s, and `pytest --durations` shows what each took.
CELL_TIMEOUT = 300


def _kernel_available() -> None:
    from jupyter_client.kernelspec import KernelSpecManager, NoSuchKernel

    try:
        KernelSpecManager().get_kernel_spec(KERNEL)
    except NoSuchKernel:
        pytest.fail(f"no Jupyter kernel {KERNEL!r}: install ipykernel (pip install -e .[test]) "
                    "or run `python -m ipykernel install --user`")


def test_notebooks_exist():
    assert NOTEBOOKS, f"no notebooks found in {NOTEBOOK_DIR}"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_runs(path):
    _kernel_available()
    nb = nbformat.read(path, as_version=4)
    client = nbclient.NotebookClient(
        nb, timeout=CELL_TIMEOUT, kernel_name=KERNEL,
        resources={"metadata": {"path": str(path.parent)}},  # the kernel's working folder
    )
    env = {**os.environ, "MPLBACKEND": "Agg"}
    client.execute(env=env)  # raises CellExecutionError naming the cell that failed
    errors = [out for cell in nb.cells if cell.cell_type == "code"
              for out in cell.get("outputs", []) if out.get("output_type") == "error"]
    assert not errors, f"{path.name}: {errors[0]['ename']}: {errors[0]['evalue']}"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_is_committed_with_its_outputs(path):
    # stored executed, so they read as documentation on GitHub; the run above checks
    # that the code still produces them (regenerate with docs/run_notebooks.py)
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    code = [cell for cell in nb.cells if cell.cell_type == "code"]
    counts = [cell.get("execution_count") for cell in code]
    assert counts == list(range(1, len(code) + 1)), (
        f"{path.name}: execution counts {counts}: run it top to bottom in a fresh kernel "
        "(python docs/run_notebooks.py) before committing")
    errors = [out for cell in code for out in cell.get("outputs", [])
              if out.get("output_type") == "error"]
    assert not errors, f"{path.name} is stored with an error output"
    assert nb.metadata.get("kernelspec", {}).get("name") == KERNEL, (
        f"{path.name}: kernelspec must be {KERNEL!r}")
