"""Every notebook runs top to bottom on the CPU, so none can rot."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))


def test_there_are_notebooks():
    assert len(NOTEBOOKS) >= 1


def test_notebooks_are_what_build_py_writes():
    """The cell sources live in notebooks/_build.py; the .ipynb files must be rebuilt from it."""
    spec = importlib.util.spec_from_file_location("_nb_build", ROOT / "notebooks" / "_build.py")
    build = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(build)
    assert sorted(build.NOTEBOOKS) == [p.name for p in NOTEBOOKS]
    for path in NOTEBOOKS:
        want = build.build(path.name, build.NOTEBOOKS[path.name])
        have = nbformat.read(path, as_version=4)
        assert [(c.cell_type, c.source) for c in have.cells] == [(c.cell_type, c.source) for c in want.cells], \
            f"{path.name} is stale: run python notebooks/_build.py"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_executes(path, tmp_path, monkeypatch):
    nb = nbformat.read(path, as_version=4)
    assert all(not c.get("outputs") for c in nb.cells if c.cell_type == "code"), "commit notebooks without outputs"
    monkeypatch.setenv("CPGJAX_NOTEBOOK_OUT", str(tmp_path))
    # The notebooks import the cpgjax of this checkout, not whichever one is installed.
    monkeypatch.setenv("CPGJAX_REPO", str(ROOT))
    client = NotebookClient(nb, timeout=900, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}})
    client.execute()
    errors = [o for c in nb.cells for o in c.get("outputs", []) if o.get("output_type") == "error"]
    assert not errors, [(e["ename"], e["evalue"]) for e in errors]
    # The first code cell says which cpgjax it imported: this checkout's.
    first = next(c for c in nb.cells if c.cell_type == "code")
    text = "".join(o.get("text", "") for o in first.get("outputs", []) if o.get("output_type") == "stream")
    assert f"from {ROOT / 'cpgjax'}" in text, text
    # Figures were drawn (matplotlib inline output), not just code run.
    images = [o for c in nb.cells for o in c.get("outputs", []) if "image/png" in o.get("data", {})]
    assert images
