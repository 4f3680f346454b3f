"""The single-precision C ABI (``cargo build --release -p aerman-ffi
--features f32``, include/aerman_f32.h) against the double-precision one on
the recorded 2,000-step sequence of the C test (examples/c/export_sequence.py,
seed 3): the C replay program is compiled twice (``make -C examples/c`` and
``make -C examples/c f32``) and both outputs are compared step by step.

Needs cargo, make and cc (each test skips, naming the missing tool). The f32
library is built in its own target directory (target/f32) so that the f64
one (target/release) stays.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest

from ffi_support import exporter as _exporter
from ffi_support import need as _need
from ffi_support import run as _run

ROOT = Path(__file__).resolve().parents[1]
REPLAY = {"f64": ROOT / "target/c/aerman_replay", "f32": ROOT / "target/c/aerman_replay_f32"}
SATURATED = 1  # AERMAN_STATUS_SATURATED


@pytest.fixture(scope="module")
def replays() -> dict[str, Path]:
    _need("cargo", "make", "cc")
    _run(["cargo", "build", "--release", "-p", "aerman-ffi"])
    f32 = ["--features", "f32", "--target-dir", "target/f32"]
    _run(["cargo", "build", "--release", "-p", "aerman-ffi", *f32])
    _run(["make", "-C", "examples/c"])
    _run(["make", "-C", "examples/c", "f32"])
    assert all(p.is_file() for p in REPLAY.values())
    return REPLAY


def _replay(exe: Path, seq: Path) -> np.ndarray:
    r = subprocess.run([str(exe), str(seq)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    return np.array([[float(x) for x in line.split()] for line in r.stdout.splitlines()])


@pytest.mark.parametrize("exact,reject", [(False, False), (True, True)])
def test_f32_replay_matches_f64(
    replays: dict[str, Path], tmp_path: Path, exact: bool, reject: bool
) -> None:
    """Same return codes and status bits on every step, except steps within
    a stated tolerance of a threshold: a step may differ only where the f64
    thrust or torque demand lies within 1e-3 relative of the f32 one (none
    does on this sequence: measured 0 differing steps of 2,000 with both
    option sets; asserted at most 2). Rotor speeds within 0.5 rad/s (the
    issue's bound) wherever neither build saturates; measured worst 3.3e-4
    (eq21) and 4.9e-4 rad/s (exact), asserted ≤ 1e-3 (2x). Saturated steps
    (rotors at their limits, the prioritised programs) measured worst
    2.1e-3 and 5.1e-2 rad/s; asserted ≤ 0.1 rad/s (2x)."""
    ex = _exporter()
    rec = ex.record(steps=2000, seed=3, exact=exact, reject_unmodelled=reject)
    seq = ex.write(rec, tmp_path / "sequence.txt")
    a, b = _replay(replays["f64"], seq), _replay(replays["f32"], seq)
    assert a.shape == b.shape == (2000, 14)
    assert (a[:, 0] == b[:, 0]).all(), "return codes differ"
    differ = a[:, 1] != b[:, 1]
    assert differ.sum() <= 2, np.nonzero(differ)[0]
    for k in np.nonzero(differ)[0]:
        near = np.abs(a[k, 10:14] - b[k, 10:14]) <= 1e-3 * np.maximum(np.abs(a[k, 10:14]), 1.0)
        assert near.all(), f"step {k}: status {a[k, 1]:.0f} vs {b[k, 1]:.0f} away from a threshold"
    same = ~differ
    unsat = same & ((a[:, 1].astype(int) & SATURATED) == 0)
    sat = same & ~unsat
    assert unsat.sum() >= 700 and sat.sum() >= 1000, (unsat.sum(), sat.sum())
    dw = np.abs(a[:, 4:10] - b[:, 4:10]).max(axis=1)
    assert dw[unsat].max() <= 0.5
    assert dw[unsat].max() <= 1e-3, dw[unsat].max()
    assert dw[sat].max() <= 0.1, dw[sat].max()
