"""``aerman estimate MODEL.toml LOG.csv -o OUT.csv`` and ``aerman.metrics``.

Bad logs: each is refused with exit code 2 and a message on
stderr naming the column and, where one row is at fault, its line number in
the file; no OUT.csv is written and no temporary file is left behind. A good
log gives OUT.csv with one row per input row, equal to a direct replay through
``aerman.DisturbanceEstimator``, and the per-axis table. The metrics are
checked on arrays whose MAPD, masked MAPD and NRMSE are worked out by hand.
Over 400 lines: one refused-log case per column rule, each a few lines.
"""

from __future__ import annotations

import csv
import math
import re

import numpy as np
import pytest

import aerman
from aerman import metrics
from aerman.cli import main
from conftest import PAPER_MODEL

# A static, tilted hover with the arm held still: every estimate is the
# gravity moment m_s r_oc × Rᵀ g e3, which the tau columns carry.
EULER = np.array([0.05, -0.04, 0.3])
Q = np.array([0.4, -1.1])


def _tau_static(model):
    _, tau = model.disturbance(
        Q, np.zeros(2), np.zeros(2), EULER, np.zeros(3), np.zeros(3), np.zeros(3), exact=False
    )
    return tau


def good_rows(model, n=800, dt=1e-3):
    tau = _tau_static(model)
    rows = []
    for k in range(n):
        rows.append(
            {
                "t": k * dt,
                "x": 0.0,
                "y": 0.0,
                "z": -1.0,
                "vx": 0.0,
                "vy": 0.0,
                "vz": 0.0,
                "roll": EULER[0],
                "pitch": EULER[1],
                "yaw": EULER[2],
                "wx": 0.0,
                "wy": 0.0,
                "wz": 0.0,
                "q1": Q[0],
                "q2": Q[1],
                "qd1": 0.0,
                "qd2": 0.0,
                "tau_x": tau[0],
                "tau_y": tau[1],
                "tau_z": tau[2],
            }
        )
    return rows


def write_log(path, rows, cols=None, raw=None):
    """Write rows (dicts) with the given header order; ``raw`` overrides cells
    as {(row_index, column): text}."""
    cols = cols if cols is not None else list(rows[0].keys())
    raw = raw or {}
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for i, r in enumerate(rows):
            w.writerow([raw.get((i, c), repr(float(r[c])) if c in r else "0") for c in cols])
    return path


@pytest.fixture(scope="module")
def model():
    return aerman.load_model(PAPER_MODEL)


def run_bad(tmp_path, capsys, log_path):
    """Run the CLI on a bad log in its own folder; return stderr, having
    asserted exit code 2 and that nothing was written."""
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    out = out_dir / "OUT.csv"
    before = sorted(p.name for p in tmp_path.iterdir())
    code = main(["estimate", str(PAPER_MODEL), str(log_path), "-o", str(out)])
    err = capsys.readouterr().err
    assert code == 2, err
    assert not out.exists()
    assert list(out_dir.iterdir()) == [], list(out_dir.iterdir())
    assert sorted(p.name for p in tmp_path.iterdir()) == before
    assert err.startswith("aerman: error: "), err
    assert str(log_path) in err, err
    return err


# ---------------------------------------------------------------------------
# bad logs
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("col", ["t", "z", "vy", "pitch", "wz"])
def test_missing_required_column(tmp_path, capsys, model, col):
    """A required column that is absent is named."""
    rows = good_rows(model, 20)
    cols = [c for c in rows[0] if c != col]
    err = run_bad(tmp_path, capsys, write_log(tmp_path / "log.csv", rows, cols))
    assert f"missing column '{col}'" in err, err


def test_non_increasing_t_names_line(tmp_path, capsys, model):
    """t that repeats on data row 6 (file line 7: the header is line 1) is
    refused naming column t and line 7."""
    rows = good_rows(model, 20)
    rows[5]["t"] = rows[4]["t"]
    err = run_bad(tmp_path, capsys, write_log(tmp_path / "log.csv", rows))
    assert "line 7" in err and "'t'" in err and "increasing" in err, err


def test_decreasing_t_names_line(tmp_path, capsys, model):
    """t going backwards on data row 11 (line 12) is refused naming line 12."""
    rows = good_rows(model, 20)
    rows[10]["t"] = -1.0
    err = run_bad(tmp_path, capsys, write_log(tmp_path / "log.csv", rows))
    assert "line 12" in err and "'t'" in err, err


@pytest.mark.parametrize("text", ["nan", "NaN", "inf", "-inf"])
@pytest.mark.parametrize("col,row", [("wy", 3), ("q2", 10), ("tau_z", 0)])
def test_non_finite_value_names_column_and_line(tmp_path, capsys, model, text, col, row):
    """NaN or inf in a cell is refused naming the column and its line."""
    rows = good_rows(model, 20)
    err = run_bad(tmp_path, capsys, write_log(tmp_path / "log.csv", rows, raw={(row, col): text}))
    assert f"line {row + 2}" in err and f"'{col}'" in err and "non-finite" in err, err


@pytest.mark.parametrize("text", ["abc", "", "1.0.0", "0x10"])
def test_non_numeric_value_names_column_and_line(tmp_path, capsys, model, text):
    """Text that is not a number (or an empty cell) is refused naming column and line."""
    rows = good_rows(model, 20)
    err = run_bad(tmp_path, capsys, write_log(tmp_path / "log.csv", rows, raw={(7, "vx"): text}))
    assert "line 9" in err and "'vx'" in err and "not a number" in err, err


@pytest.mark.parametrize(
    "col,text,extra",
    [("q1", "1e300", []), ("wx", "-2e7", []), ("w3", "-5.0", [f"w{i}" for i in range(1, 7)])],
)
def test_value_the_estimator_refuses_names_column_and_line(
    tmp_path, capsys, model, col, text, extra
):
    """A finite value the estimator refuses (beyond its input range of ±1e6,
    or a negative rotor speed) on data row 9 is a bad log like any other:
    exit 2, the message names the column and line 10, nothing is written
    (not a traceback)."""
    rows = good_rows(model, 20)
    for r in rows:
        r.update({c: 560.0 for c in extra})
    err = run_bad(
        tmp_path, capsys, write_log(tmp_path / "log.csv", rows, list(rows[0]), raw={(8, col): text})
    )
    assert "line 10" in err and f"'{col}'" in err, err


def test_extra_joint_column_is_wrong_joint_count(tmp_path, capsys, model):
    """q3 in a log for the two-joint paper arm: wrong joint count, naming q3."""
    rows = good_rows(model, 20)
    cols = [*rows[0], "q3"]
    err = run_bad(tmp_path, capsys, write_log(tmp_path / "log.csv", rows, cols))
    assert "wrong joint count" in err and "q3" in err and "2 joints" in err, err


def test_missing_joint_rate_is_wrong_joint_count(tmp_path, capsys, model):
    """qd2 absent: wrong joint count, naming qd2."""
    rows = good_rows(model, 20)
    cols = [c for c in rows[0] if c != "qd2"]
    err = run_bad(tmp_path, capsys, write_log(tmp_path / "log.csv", rows, cols))
    assert "wrong joint count" in err and "qd2" in err, err


def test_partial_qdd_is_wrong_joint_count(tmp_path, capsys, model):
    """qdd1 without qdd2: the optional q̈ group must cover every joint."""
    rows = good_rows(model, 20)
    cols = [*rows[0], "qdd1"]
    err = run_bad(tmp_path, capsys, write_log(tmp_path / "log.csv", rows, cols))
    assert "qdd2" in err, err


@pytest.mark.parametrize(
    "group,drop",
    [
        (["ax", "ay", "az"], "az"),
        ([f"w{i}" for i in range(1, 7)], "w4"),
        (["F_x", "F_y", "F_z"], "F_y"),
    ],
)
def test_partial_optional_group(tmp_path, capsys, model, group, drop):
    """An optional group with a member missing names the missing column."""
    rows = good_rows(model, 20)
    cols = list(rows[0]) + [c for c in group if c != drop]
    err = run_bad(tmp_path, capsys, write_log(tmp_path / "log.csv", rows, cols))
    assert f"missing column '{drop}'" in err, err


def test_partial_tau_group(tmp_path, capsys, model):
    """The measured torque group with tau_y missing names tau_y."""
    rows = good_rows(model, 20)
    cols = [c for c in rows[0] if c != "tau_y"]
    err = run_bad(tmp_path, capsys, write_log(tmp_path / "log.csv", rows, cols))
    assert "missing column 'tau_y'" in err, err


def test_empty_file(tmp_path, capsys):
    """An empty file is refused (no header row)."""
    p = tmp_path / "log.csv"
    p.write_text("")
    err = run_bad(tmp_path, capsys, p)
    assert "empty" in err, err


def test_header_only(tmp_path, capsys, model):
    """A header without data rows is refused, saying how many rows it found."""
    p = tmp_path / "log.csv"
    p.write_text(",".join(list(good_rows(model, 1)[0])) + "\n")
    err = run_bad(tmp_path, capsys, p)
    assert "found 0" in err, err


def test_non_uniform_dt_names_line(tmp_path, capsys, model):
    """A 5 ms gap in a 1 kHz log (data row 101, line 102) is refused naming t
    and line 102: the filter runs at a fixed rate."""
    rows = good_rows(model, 200)
    for r in rows[100:]:
        r["t"] += 4e-3
    err = run_bad(tmp_path, capsys, write_log(tmp_path / "log.csv", rows))
    assert "line 102" in err and "'t'" in err, err


def test_short_row_names_line(tmp_path, capsys, model):
    """A row with fewer fields than the header names its line."""
    rows = good_rows(model, 20)
    p = write_log(tmp_path / "log.csv", rows)
    lines = p.read_text().splitlines()
    lines[5] = ",".join(lines[5].split(",")[:4])
    p.write_text("\n".join(lines) + "\n")
    err = run_bad(tmp_path, capsys, p)
    assert "line 6" in err, err


def test_duplicate_column(tmp_path, capsys, model):
    """A column that appears twice is refused naming it."""
    rows = good_rows(model, 20)
    cols = [*rows[0], "wx"]
    err = run_bad(tmp_path, capsys, write_log(tmp_path / "log.csv", rows, cols))
    assert "'wx'" in err and "twice" in err, err


def test_missing_log_file(tmp_path, capsys):
    """A log path that does not exist is refused naming it."""
    err = run_bad(tmp_path, capsys, tmp_path / "nope.csv")
    assert "cannot read" in err, err


def test_bad_model_file(tmp_path, capsys, model):
    """A model file that is not TOML is refused (exit 2) naming the file, and
    nothing is written."""
    bad_model = tmp_path / "m.toml"
    bad_model.write_text("this is = = not toml")
    log = write_log(tmp_path / "log.csv", good_rows(model, 20))
    out = tmp_path / "OUT.csv"
    code = main(["estimate", str(bad_model), str(log), "-o", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and str(bad_model) in err and not out.exists()


def test_existing_output_untouched_on_error(tmp_path, capsys, model):
    """A refused log leaves an existing OUT.csv exactly as it was."""
    out = tmp_path / "OUT.csv"
    out.write_text("previous contents\n")
    rows = good_rows(model, 20)
    rows[3]["t"] = 0.0
    log = write_log(tmp_path / "log.csv", rows)
    assert main(["estimate", str(PAPER_MODEL), str(log), "-o", str(out)]) == 2
    capsys.readouterr()
    assert out.read_text() == "previous contents\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["OUT.csv", "log.csv"]


# ---------------------------------------------------------------------------
# a good log
# ---------------------------------------------------------------------------
def test_good_log_writes_estimates_and_table(tmp_path, capsys, model):
    """800 rows of static tilted hover with measured tau columns: exit 0,
    OUT.csv has the header t,F_x,F_y,F_z,tau_x,tau_y,tau_z and one row per
    input row with t copied, F̂ = 0 and τ̂ = the static gravity moment (to
    1e-12), equal to a direct replay; stdout has the per-axis table with
    NRMSE 0.0000 and MAPD 0.00 on each axis; only OUT.csv is added to its
    folder. Columns in a shuffled order plus an extra column are accepted."""
    rows = good_rows(model, 800)
    cols = list(rows[0])
    rng = np.random.default_rng(0)
    cols = [cols[i] for i in rng.permutation(len(cols))] + ["comment"]
    log = write_log(tmp_path / "log.csv", rows, cols)
    out_dir = tmp_path / "res"
    out_dir.mkdir()
    out = out_dir / "OUT.csv"
    code = main(["estimate", str(PAPER_MODEL), str(log), "-o", str(out)])
    cap = capsys.readouterr()
    assert code == 0, cap.err
    assert [p.name for p in out_dir.iterdir()] == ["OUT.csv"]
    with open(out, newline="") as fh:
        r = list(csv.reader(fh))
    assert r[0] == ["t", "F_x", "F_y", "F_z", "tau_x", "tau_y", "tau_z"]
    data = np.array(r[1:], float)
    assert data.shape == (800, 7)
    np.testing.assert_array_equal(data[:, 0], [row["t"] for row in rows])
    tau = _tau_static(model)
    np.testing.assert_allclose(data[:, 1:4], 0.0, atol=1e-12)
    np.testing.assert_allclose(data[:, 4:7], np.tile(tau, (800, 1)), atol=1e-12)
    est = aerman.DisturbanceEstimator(model, dt=1e-3)
    replay = np.array(
        [
            np.concatenate(
                est.update(
                    np.array([0.0, 0.0, -1.0]), np.zeros(3), EULER, np.zeros(3), Q, np.zeros(2)
                )
            )
            for _ in range(800)
        ]
    )
    np.testing.assert_array_equal(data[:, 1:], replay)
    table = [ln for ln in cap.out.splitlines() if ln.startswith("| ")]
    assert table[0].startswith("| axis | MAPD (%) | masked MAPD (%) | NRMSE |")
    body = {ln.split("|")[1].strip(): [c.strip() for c in ln.split("|")[2:5]] for ln in table[1:]}
    assert set(body) == {"x", "y", "z"}
    for axis, (mapd, masked, nrmse) in body.items():
        assert mapd == "0.00" and masked == "0.00" and nrmse == "0.0000", (axis, body)
    assert "800 rows" in cap.out


def _printed_tables(out):
    """{title word: {axis: (MAPD, masked MAPD, NRMSE)}} parsed from stdout."""
    tables, name = {}, None
    for ln in out.splitlines():
        if " vs measured" in ln:
            name = ln.split()[0]
            tables[name] = {}
        elif ln.startswith("| ") and not ln.startswith("| axis") and name is not None:
            cells = [c.strip() for c in ln.split("|")[1:5]]
            tables[name][cells[0]] = tuple(float(c) for c in cells[1:])
    return tables


def _metrics_by_hand(est, meas):
    """MAPD, masked MAPD (|meas| ≥ 10 % of the axis RMS) and NRMSE per axis,
    written from their definitions (docs/derivations.md#mapd)."""
    out = {}
    for i, axis in enumerate("xyz"):
        e, m = est[:, i], meas[:, i]
        rms = math.sqrt(sum(v * v for v in m) / len(m))
        ratios = [abs((a - b) / b) for a, b in zip(e, m, strict=True)]
        kept = [abs((a - b) / b) for a, b in zip(e, m, strict=True) if abs(b) >= 0.1 * rms]
        err = math.sqrt(sum((a - b) ** 2 for a, b in zip(e, m, strict=True)) / len(m))
        out[axis] = (100.0 * sum(ratios) / len(ratios), 100.0 * sum(kept) / len(kept), err / rms)
    return out


def test_good_log_with_all_optional_columns(tmp_path, capsys, model):
    """All optional groups present (qdd, accelerometer, rotor speeds, F and tau
    measured) and --exact: OUT.csv equals, bit for bit, a direct replay through
    ``aerman.DisturbanceEstimator(exact=True)`` with every optional input; the
    printed tau_dis and F_dis tables equal MAPD / masked MAPD / NRMSE worked
    out here from OUT.csv and the measured columns after the first 0.5 s (to
    the printed digits: half a unit of the last place)."""
    n = 700
    rows = good_rows(model, n)
    hover = math.sqrt(model.mass_total * model.gravity / (6 * model.rotors.thrust_coeff))
    from reference import euler_zyx

    f_b = euler_zyx(EULER).T @ np.array([0.0, 0.0, -model.gravity])
    rng = np.random.default_rng(5)
    speeds = hover + rng.normal(0.0, 5.0, (n, 6))
    tau_meas = np.array([[r["tau_x"], r["tau_y"], r["tau_z"]] for r in rows])
    tau_meas *= 1.0 + 0.05 * np.sin(np.arange(n)[:, None] * 0.01 + np.arange(3))
    f_meas = np.array([0.1, -0.2, 0.3]) + 0.05 * rng.standard_normal((n, 3))
    for k, r in enumerate(rows):
        r.update(qdd1=0.0, qdd2=0.0, ax=f_b[0], ay=f_b[1], az=f_b[2])
        r.update(tau_x=tau_meas[k, 0], tau_y=tau_meas[k, 1], tau_z=tau_meas[k, 2])
        r.update(F_x=f_meas[k, 0], F_y=f_meas[k, 1], F_z=f_meas[k, 2])
        r.update({f"w{i}": speeds[k, i - 1] for i in range(1, 7)})
    log = write_log(tmp_path / "log.csv", rows)
    out = tmp_path / "OUT.csv"
    code = main(["estimate", str(PAPER_MODEL), str(log), "-o", str(out), "--exact"])
    cap = capsys.readouterr()
    assert code == 0, cap.err
    assert "exact" in cap.out and f"{n} rows" in cap.out
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    assert data.shape == (n, 7)

    # the replay runs at the log's rate: the median sample interval of t
    dt_log = float(np.median(np.diff([r["t"] for r in rows])))
    est = aerman.DisturbanceEstimator(model, dt=dt_log, exact=True)
    replay = np.array(
        [
            np.concatenate(
                est.update(
                    np.array([0.0, 0.0, -1.0]),
                    np.zeros(3),
                    EULER,
                    np.zeros(3),
                    Q,
                    np.zeros(2),
                    qdd=np.zeros(2),
                    specific_force=f_b,
                    rotor_speeds=speeds[k],
                )
            )
            for k in range(n)
        ]
    )
    np.testing.assert_array_equal(data[:, 1:], replay)
    # the rotor speeds reached the estimator: the replay without them differs
    plain = aerman.DisturbanceEstimator(model, dt=dt_log, exact=True)
    no_rotors = np.array(
        [
            np.concatenate(
                plain.update(
                    np.array([0.0, 0.0, -1.0]),
                    np.zeros(3),
                    EULER,
                    np.zeros(3),
                    Q,
                    np.zeros(2),
                    qdd=np.zeros(2),
                    specific_force=f_b,
                )
            )
            for _ in range(n)
        ]
    )
    assert np.abs(no_rotors - replay).max() > 1e-6

    keep = data[:, 0] >= 0.5 - 1e-12
    assert keep.sum() == n - 500
    printed = _printed_tables(cap.out)
    assert set(printed) == {"tau_dis", "F_dis"}
    for name, est_cols, meas in (
        ("tau_dis", data[:, 4:7], tau_meas),
        ("F_dis", data[:, 1:4], f_meas),
    ):
        expected = _metrics_by_hand(est_cols[keep], meas[keep])
        assert set(printed[name]) == {"x", "y", "z"}
        for axis, (mapd, masked, nrmse) in printed[name].items():
            want = expected[axis]
            assert abs(mapd - want[0]) <= 0.005 + 1e-9, (name, axis, mapd, want)
            assert abs(masked - want[1]) <= 0.005 + 1e-9, (name, axis, masked, want)
            assert abs(nrmse - want[2]) <= 0.00005 + 1e-9, (name, axis, nrmse, want)
        # not a trivial table: the measured columns differ from the estimate
        assert min(v[2] for v in printed[name].values()) > 0.001


# ---------------------------------------------------------------------------
# metrics
# ---------------------------------------------------------------------------
def test_mapd_known_values():
    """MAPD = mean |(est − meas) / meas| × 100: 10 % errors on every sample
    give 10 %; one sample off by 100 % among four gives 25 %."""
    assert metrics.mapd([1.1, 2.2, -2.7], [1.0, 2.0, -3.0]) == pytest.approx(10.0, rel=1e-12)
    assert metrics.mapd([2.0, 1.0, 1.0, 1.0], [1.0, 1.0, 1.0, 1.0]) == pytest.approx(25.0)


def test_mapd_blows_up_at_zero_crossing():
    """A measured zero makes MAPD infinite (as the paper defines it); the
    masked MAPD skips it."""
    est, meas = np.array([1.1, 0.1, -2.2]), np.array([1.0, 0.0, -2.0])
    assert math.isinf(metrics.mapd(est, meas))
    assert metrics.masked_mapd(est, meas) == pytest.approx(10.0, rel=1e-12)


def test_masked_mapd_threshold():
    """Samples with |meas| < 10 % of the axis RMS are skipped: meas = [10, 10,
    10, 0.5] has RMS ≈ 8.66, so 0.5 is skipped and 0.9 is kept at a 0.1 fraction."""
    meas = np.array([10.0, 10.0, 10.0, 0.5])
    est = np.array([11.0, 9.0, 10.0, 5.0])
    rms = math.sqrt(np.mean(meas**2))
    assert 0.5 < 0.1 * rms < 0.9
    assert metrics.masked_mapd(est, meas) == pytest.approx((10 + 10 + 0) / 3, rel=1e-12)
    meas2 = np.array([10.0, 10.0, 10.0, 0.9])
    est2 = np.array([10.0, 10.0, 10.0, 1.8])
    assert metrics.masked_mapd(est2, meas2) == pytest.approx(25.0, rel=1e-12)


def test_masked_mapd_of_all_zero_axis_is_nan():
    """An axis whose measurement is zero throughout (rms 0) has no sample to
    divide by: the masked MAPD is undefined (NaN, as nrmse gives), not inf."""
    with np.errstate(all="raise"):
        assert math.isnan(metrics.masked_mapd([1.0, -1.0], [0.0, 0.0]))


def test_nrmse_known_values():
    """NRMSE = rms(est − meas) / rms(meas): meas = [3, −4] (rms √12.5) and
    error [1, −1] (rms 1) give 1/√12.5; est = meas gives 0; an all-zero
    measurement gives NaN."""
    assert metrics.nrmse([4.0, -5.0], [3.0, -4.0]) == pytest.approx(
        1.0 / math.sqrt(12.5), rel=1e-12
    )
    assert metrics.nrmse([3.0, -4.0], [3.0, -4.0]) == 0.0
    assert math.isnan(metrics.nrmse([1.0, 2.0], [0.0, 0.0]))


def test_axis_table_and_format():
    """axis_table gives one row per axis with the three measures, and
    format_table renders them as a Markdown table with 2/2/4 decimals."""
    meas = np.array([[1.0, 2.0, 4.0], [1.0, -2.0, 4.0]])
    est = meas * np.array([1.1, 1.0, 0.5])
    rows = metrics.axis_table(est, meas)
    assert [r["axis"] for r in rows] == ["x", "y", "z"]
    assert rows[0]["mapd_pct"] == pytest.approx(10.0)
    assert rows[1]["nrmse"] == 0.0
    assert rows[2]["masked_mapd_pct"] == pytest.approx(50.0)
    text = metrics.format_table("T", rows)
    assert re.search(r"^\| x \| 10\.00 \| 10\.00 \| 0\.1000 \|$", text, re.M), text
    assert re.search(r"^\| z \| 50\.00 \| 50\.00 \| 0\.5000 \|$", text, re.M), text
