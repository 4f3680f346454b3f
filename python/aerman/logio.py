"""Flight logs (CSV) for ``aerman estimate``: reading with validation, and
writing without ever leaving a half-written file.

A log has a header row and, in any order (extra columns are ignored):
``t``; ``x y z`` and ``vx vy vz`` (NED, m, m/s); ``roll pitch yaw`` (rad);
``wx wy wz`` (body rates, Σ_B, rad/s); ``q1..qn`` and ``qd1..qdn`` for exactly
the model's n joints; optional ``qdd1..qddn``, ``ax ay az`` (accelerometer
specific force, Σ_B, m/s²), ``w1..wN`` (rotor speeds, rad/s, one per rotor
of the model), and a measured disturbance ``tau_x tau_y tau_z`` (Σ_B, about
O, N m) and ``F_x F_y F_z`` (NED, N).
"""

from __future__ import annotations

import csv
import math
import os
import re
import tempfile
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

import numpy as np

from . import _core


class LogError(ValueError):
    """A log file was refused; the message names the file, column and line."""


REQUIRED = ["t", "x", "y", "z", "vx", "vy", "vz", "roll", "pitch", "yaw", "wx", "wy", "wz"]
GROUPS = {
    "specific_force": ["ax", "ay", "az"],
    "rotor_speeds": [f"w{i}" for i in range(1, 7)],
    "tau_measured": ["tau_x", "tau_y", "tau_z"],
    "F_measured": ["F_x", "F_y", "F_z"],
}
_JOINT = re.compile(r"^(q|qd|qdd)(\d+)$")
_ROTOR = re.compile(r"^w(\d+)$")


def groups(n_rotors: int = 6) -> dict[str, list[str]]:
    """The optional column groups for a model with ``n_rotors`` rotors
    (``w1..wN``; :data:`GROUPS` is the hexarotor's)."""
    g = dict(GROUPS)
    g["rotor_speeds"] = [f"w{i}" for i in range(1, n_rotors + 1)]
    return g


#: The estimator refuses any input with |x| above this (the core's limit); the
#: reader refuses it first, naming the line.
INPUT_LIMIT = _core.INPUT_LIMIT


@dataclass
class FlightLog:
    """Columns of a validated log as float64 arrays (rows in file order)."""

    path: str
    t: np.ndarray
    position: np.ndarray  # (N, 3)
    velocity: np.ndarray
    euler: np.ndarray
    body_rate: np.ndarray
    q: np.ndarray  # (N, n)
    qd: np.ndarray
    qdd: np.ndarray | None
    specific_force: np.ndarray | None
    rotor_speeds: np.ndarray | None
    tau_measured: np.ndarray | None
    F_measured: np.ndarray | None

    @property
    def dt(self) -> float:
        return float(np.median(np.diff(self.t)))


def read_log(path: str | Path, n_joints: int, n_rotors: int = 6) -> FlightLog:
    """Read and validate a log for a model with ``n_joints`` joints and
    ``n_rotors`` rotors (columns ``w1..wN`` when rotor speeds are logged)."""
    p = str(path)
    gs = groups(n_rotors)
    nonneg = set(gs["rotor_speeds"])
    try:
        fh = open(p, newline="", encoding="utf-8")
    except OSError as e:
        raise LogError(f"{p}: cannot read log: {e.strerror or e}") from None
    with fh:
        reader = csv.reader(fh)
        try:
            header = next(reader)
        except StopIteration:
            raise LogError(f"{p}: empty file (no header row)") from None
        except (csv.Error, UnicodeDecodeError) as e:
            raise LogError(f"{p}: line 1: not a CSV header ({e})") from None
        header = [h.strip() for h in header]
        seen: dict[str, int] = {}
        for i, h in enumerate(header):
            if h in seen:
                raise LogError(
                    f"{p}: column {h!r} appears twice (columns {seen[h] + 1} and {i + 1})"
                )
            seen[h] = i
        for name in REQUIRED:
            if name not in seen:
                raise LogError(f"{p}: missing column {name!r}")
        for kind in ("q", "qd", "qdd"):
            idx = sorted(
                int(m.group(2)) for h in header if (m := _JOINT.match(h)) and m.group(1) == kind
            )
            if kind == "qdd" and not idx:
                continue
            expected = list(range(1, n_joints + 1))
            if idx != expected:
                extra = [f"{kind}{j}" for j in idx if j not in expected]
                missing = [f"{kind}{j}" for j in expected if j not in idx]
                what = []
                if missing:
                    what.append("missing " + ", ".join(missing))
                if extra:
                    what.append("unexpected " + ", ".join(extra))
                raise LogError(
                    f"{p}: wrong joint count: the model has {n_joints} joints, "
                    f"columns {kind}1..{kind}{n_joints} expected ({'; '.join(what)})"
                )
        extra_w = sorted(
            int(m.group(1)) for h in header if (m := _ROTOR.match(h)) and int(m.group(1)) > n_rotors
        )
        if extra_w:
            raise LogError(
                f"{p}: unexpected column 'w{extra_w[0]}': the model has {n_rotors} rotors "
                f"(columns w1..w{n_rotors})"
            )
        present = {}
        for group, cols in gs.items():
            have = [c for c in cols if c in seen]
            if have and len(have) != len(cols):
                miss = [c for c in cols if c not in seen]
                raise LogError(
                    f"{p}: missing column {miss[0]!r} (the group {' '.join(cols)} is partial)"
                )
            present[group] = bool(have)
        wanted = list(REQUIRED)
        wanted += [f"q{j}" for j in range(1, n_joints + 1)]
        wanted += [f"qd{j}" for j in range(1, n_joints + 1)]
        has_qdd = "qdd1" in seen
        if has_qdd:
            wanted += [f"qdd{j}" for j in range(1, n_joints + 1)]
        for group, cols in gs.items():
            if present[group]:
                wanted += cols
        cols_idx = [seen[c] for c in wanted]
        data: list[list[float]] = []
        lines: list[int] = []
        prev_t = -math.inf
        try:
            for row in reader:
                line = reader.line_num
                if not row or all(not c.strip() for c in row):
                    continue
                if len(row) < len(header):
                    raise LogError(
                        f"{p}: line {line}: {len(row)} fields, the header has {len(header)}"
                    )
                vals = []
                for name, ci in zip(wanted, cols_idx, strict=True):
                    s = row[ci].strip()
                    try:
                        v = float(s)
                    except ValueError:
                        raise LogError(
                            f"{p}: line {line}: column {name!r}: not a number: {s!r}"
                        ) from None
                    if not math.isfinite(v):
                        raise LogError(f"{p}: line {line}: column {name!r}: non-finite value {s!r}")
                    if abs(v) > INPUT_LIMIT:
                        raise LogError(
                            f"{p}: line {line}: column {name!r}: {s} is out of range "
                            f"(|x| <= {INPUT_LIMIT:g})"
                        )
                    if v < 0.0 and name in nonneg:
                        raise LogError(
                            f"{p}: line {line}: column {name!r}: a rotor speed cannot be "
                            f"negative ({s})"
                        )
                    vals.append(v)
                if vals[0] <= prev_t:
                    raise LogError(
                        f"{p}: line {line}: column 't' is not increasing "
                        f"({vals[0]!r} after {prev_t!r})"
                    )
                prev_t = vals[0]
                data.append(vals)
                lines.append(line)
        except csv.Error as e:
            raise LogError(f"{p}: line {reader.line_num}: malformed CSV ({e})") from None
        except UnicodeDecodeError as e:
            raise LogError(f"{p}: not UTF-8 text ({e.reason})") from None
    if len(data) < 2:
        raise LogError(f"{p}: needs at least 2 data rows, found {len(data)}")
    a = np.array(data)
    col = {name: a[:, i] for i, name in enumerate(wanted)}

    def stack(names: list[str]) -> np.ndarray:
        return np.column_stack([col[c] for c in names])

    t = col["t"]
    dts = np.diff(t)
    med = float(np.median(dts))
    bad = np.nonzero(np.abs(dts - med) > 0.1 * med)[0]
    if bad.size:
        k = int(bad[0])
        raise LogError(
            f"{p}: line {lines[k + 1]}: column 't': sample interval {dts[k]:.6g} s differs "
            f"from the log's {med:.6g} s by more than 10 % (the filter runs at a fixed rate)"
        )
    n = n_joints
    return FlightLog(
        path=p,
        t=t,
        position=stack(["x", "y", "z"]),
        velocity=stack(["vx", "vy", "vz"]),
        euler=stack(["roll", "pitch", "yaw"]),
        body_rate=stack(["wx", "wy", "wz"]),
        q=stack([f"q{j}" for j in range(1, n + 1)]),
        qd=stack([f"qd{j}" for j in range(1, n + 1)]),
        qdd=stack([f"qdd{j}" for j in range(1, n + 1)]) if has_qdd else None,
        specific_force=stack(gs["specific_force"]) if present["specific_force"] else None,
        rotor_speeds=stack(gs["rotor_speeds"]) if present["rotor_speeds"] else None,
        tau_measured=stack(gs["tau_measured"]) if present["tau_measured"] else None,
        F_measured=stack(gs["F_measured"]) if present["F_measured"] else None,
    )


def _umask_mode() -> int:
    """The mode a plain ``open`` would give a new file (mkstemp uses 0600)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def _write_atomic(path: str | Path, fill: Callable[[TextIO], None], newline: str | None) -> None:
    """Write through a temporary file in the destination folder (``fill``
    gets the open text file), fsync, give it a plain file's mode, rename:
    the destination is either the whole new file or untouched."""
    dest = Path(path)
    dest.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{dest.name}.", suffix=".tmp", dir=dest.parent)
    try:
        with os.fdopen(fd, "w", newline=newline, encoding="utf-8") as fh:
            fill(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, _umask_mode())
        os.replace(tmp, dest)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def write_csv_atomic(
    path: str | Path, header: Sequence[str], rows: Iterable[Sequence[float]]
) -> None:
    """A CSV with ``header``; floats written exactly (``repr``)."""

    def fill(fh: TextIO) -> None:
        w = csv.writer(fh)
        w.writerow(header)
        for r in rows:
            w.writerow([repr(float(v)) for v in r])

    _write_atomic(path, fill, newline="")


def write_text_atomic(path: str | Path, text: str) -> None:
    """A text file (``\n`` line ends)."""

    def fill(fh: TextIO) -> None:
        fh.write(text)

    _write_atomic(path, fill, newline="\n")


LOG_HEADER_BASE = REQUIRED


def log_header(
    n_joints: int,
    qdd: bool = True,
    specific_force: bool = True,
    rotor_speeds: bool = True,
    measured: bool = True,
    n_rotors: int = 6,
) -> list[str]:
    """The column names of a log written by aerman's experiments."""
    h = list(REQUIRED)
    h += [f"q{j}" for j in range(1, n_joints + 1)]
    h += [f"qd{j}" for j in range(1, n_joints + 1)]
    if qdd:
        h += [f"qdd{j}" for j in range(1, n_joints + 1)]
    if specific_force:
        h += GROUPS["specific_force"]
    if rotor_speeds:
        h += groups(n_rotors)["rotor_speeds"]
    if measured:
        h += GROUPS["tau_measured"] + GROUPS["F_measured"]
    return h
