"""Shared by the tests that build and run the C ABI: tool checks, a command
that must succeed, and the example's sequence exporter."""

from __future__ import annotations

import importlib.util
import shutil
import subprocess
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[1]


def need(*tools: str) -> None:
    """Skip when a build tool is not on PATH."""
    for t in tools:
        if shutil.which(t) is None:
            pytest.skip(f"{t} not found on PATH")


def run(cmd: list[str], **kw: Any) -> subprocess.CompletedProcess[str]:
    """``cmd`` in the repository root; fails the test with its output if it fails."""
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, **kw)
    assert r.returncode == 0, f"{' '.join(cmd)} failed:\n{r.stdout}\n{r.stderr}"
    return r


def exporter() -> ModuleType:
    """``examples/c/export_sequence.py`` as a module."""
    path = ROOT / "examples" / "c" / "export_sequence.py"
    spec = importlib.util.spec_from_file_location("aerman_export_sequence", path)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod
