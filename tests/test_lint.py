import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def tool(name: str) -> str:
    """The dev tool ``name`` (on PATH or beside this Python). Missing, the test fails: a
    skip would let a run without the dev extra pass as if the tree were clean."""
    path = shutil.which(name) or str(Path(sys.executable).parent / name)
    if not Path(path).exists():
        pytest.fail(f"{name} is not installed: install the dev extra (pip install -e '.[dev]')")
    return path


def test_ruff_check_passes():
    ruff = tool("ruff")
    r = subprocess.run(
        [ruff, "check", "vgn", "app", "tests", "bench", "scenes"], cwd=REPO, capture_output=True, text=True
    )
    assert r.returncode == 0, r.stdout[-3000:]


def test_the_tree_is_ruff_formatted():
    ruff = tool("ruff")
    r = subprocess.run(
        [ruff, "format", "--check", "vgn", "app", "tests", "bench", "scenes"],
        cwd=REPO,
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stdout[-3000:]


def test_mypy_passes_on_the_whole_tree():
    mypy = tool("mypy")
    r = subprocess.run([mypy], cwd=REPO, capture_output=True, text=True)  # files and settings: pyproject.toml
    assert r.returncode == 0, r.stdout[-3000:]


def test_a_missing_dev_tool_fails_the_lint_tests(monkeypatch):
    """Without the dev extra the lint tests fail, saying what to install; they do not skip."""
    monkeypatch.setattr(shutil, "which", lambda name: None)
    with pytest.raises(pytest.fail.Exception, match=r"no-such-tool is not installed: install the dev extra"):
        tool("no-such-tool")
