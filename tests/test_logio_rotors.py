"""Flight logs carry one rotor-speed column per rotor of the model (w1..wN)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from aerman.logio import LogError, log_header, read_log, write_csv_atomic


def _write(path: Path, header: list[str], rows: int = 3) -> None:
    data = np.zeros((rows, len(header)))
    data[:, 0] = np.arange(rows) * 1e-3
    for j, h in enumerate(header):
        if h.startswith("w") and h[1:].isdigit():
            data[:, j] = 500.0 + j
    write_csv_atomic(path, header, data)


def test_a_quadrotor_log_reads_four_rotor_speeds(tmp_path: Path) -> None:
    p = tmp_path / "quad.csv"
    h = log_header(2, qdd=False, measured=False, n_rotors=4)
    assert [c for c in h if c.startswith("w") and c[1:].isdigit()] == ["w1", "w2", "w3", "w4"]
    _write(p, h)
    log = read_log(p, 2, n_rotors=4)
    assert log.rotor_speeds is not None and log.rotor_speeds.shape == (3, 4)


def test_a_rotor_column_beyond_the_model_is_refused(tmp_path: Path) -> None:
    p = tmp_path / "hex_for_quad.csv"
    _write(p, log_header(2, qdd=False, measured=False, n_rotors=6))
    with pytest.raises(
        LogError, match=r"hex_for_quad\.csv: unexpected column 'w5': the model has 4"
    ):
        read_log(p, 2, n_rotors=4)


def test_a_partial_rotor_group_names_the_missing_column(tmp_path: Path) -> None:
    p = tmp_path / "partial.csv"
    h = [c for c in log_header(2, qdd=False, measured=False, n_rotors=8) if c != "w7"]
    _write(p, h)
    with pytest.raises(LogError, match=r"missing column 'w7'"):
        read_log(p, 2, n_rotors=8)
