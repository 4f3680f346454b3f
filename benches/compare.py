"""One run, one table: the per-call cost of the estimate-and-control step and of
its model part in Rust, from Python, in the numpy reference and in Pinocchio.
Over 400 lines because every row of the one table is measured here, in one
run, so that ratios between rows compare like with like.

    python benches/compare.py [--quick] [--arms paper,seven] [--no-callgrind]
                              [--old-tree /path/to/6128c40/worktree]
                              [--json OUT.json] [--markdown OUT.md]

The run ends with the firmware-grade targets table: every target with its
measured value in f64 and f32 side by side and met or MISS (see
``firmware_targets``): the nominal step as a ratio against a build of
commit 6128c40 run alternately in the same run (``--old-tree``: a git
worktree of that commit, ``git worktree add <dir> 6128c40``; its own
``target/``), instructions per step, the 7-link step, the worst step of the
fuzzed saturating sequence (``worst_case`` example) against the median, the
worst step's instructions, the instructions per stage (``stage_costs``
and ``stage_costs_f32`` examples), the Python binding's overhead, and the rows of
``benches/firmware.py`` (f32 numerics, code size, memory) when that file
exists.

Rows (per arm: the paper's 2-link arm and a 7-link arm, both from the Rust
fixtures of ``aerman-benches``, exported with ``step_loop --print-model``):

* ``step``: the whole estimate-and-control step. Rust: ``Controller::step_ref``
  (the output by reference; the old tree's loop calls ``Controller::step``)
  in a Rust loop (the ``step_loop`` example, wall clock, median over batches).
  Python: ``aerman.Controller.step`` with numpy arguments; its overhead over
  the Rust step is the binding (argument conversion, result array), broken
  down by the cheapest calls into the extension. Instructions per step come
  from ``valgrind --tool=callgrind``: the difference of two runs with
  different step counts, divided by the difference in steps.
* ``kin+inertia``: DH kinematics with rates and accelerations plus eq15-eq17.
  Rust loop; ``aerman.Model.inertia_params`` from Python; the numpy reference
  ``tests/reference.py`` (``RefModel.state``); Pinocchio's four calls from
  Python (forwardKinematics, centerOfMass, jacobianCenterOfMass, crba).
* ``kin+inertia+dist``: the same plus eq20/eq21. Rust loop;
  ``aerman.Model.disturbance``; ``RefModel.disturbance``. The numpy
  reference has no estimator or controller, so this is the largest part of
  the step it can be timed on; its ratio to the whole Rust step is reported
  as well (it understates the true ratio).

Times are medians of batch means (``time.perf_counter_ns``), in ns per call,
on whatever else this machine is running: compare within one run.

Every step figure is of the nominal (converged) step: the Rust examples run
``--warmup 2000`` steps first (untimed, outside the callgrind difference and
the ``stage_`` functions), the Python controller 2000 steps before it is
timed. The estimator's Kalman banks freeze at their covariance fixed point
after 850-1650 steps (``aerman_core::kalman``); the steps before cost more,
and the stage rows ``kalman_unfrozen``, ``estimator_transient`` and
``step_transient`` keep that cost visible. The 6128c40 build has no frozen
covariance (and no ``--warmup``): its step costs the same from the start.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import platform
import re
import shutil
import statistics
import subprocess
import sys
import time
import tomllib
from collections.abc import Callable
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "target" / "release" / "examples"
STEP_LOOP = EXAMPLES / "step_loop"
WORST_CASE = EXAMPLES / "worst_case"
STAGE_COSTS = EXAMPLES / "stage_costs"
STEP_LOOP_F32 = EXAMPLES / "step_loop_f32"
WORST_CASE_F32 = EXAMPLES / "worst_case_f32"
STAGE_COSTS_F32 = EXAMPLES / "stage_costs_f32"
HAS_F32 = (ROOT / "crates" / "aerman-core-f32" / "Cargo.toml").is_file()
OLD_COMMIT = "6128c40"
OLD_STEP_NS = 790.0  # 6128c40's nominal step on the paper arm, as quoted in the targets
ARMS = {"paper": "paper2", "seven": "seven7"}

TARGETS = {
    "rust_step_ns": 1000.0,
    "instructions_per_step": 10_000,
    "numpy_over_rust": 200.0,
    "python_step_ns": 5000.0,
}


def _load(name: str, path: Path) -> ModuleType:
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        sys.exit(f"compare.py: cannot load {path}")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


def _run(cmd: list[str]) -> subprocess.CompletedProcess[str]:
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"compare.py: {' '.join(cmd)} failed:\n{r.stderr}")
    return r


def machine() -> dict[str, Any]:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import numpy

    info: dict[str, Any] = {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": numpy.__version__,
        "os": platform.platform(),
    }
    rustc = shutil.which("rustc")
    if rustc:
        info["rustc"] = _run([rustc, "--version"]).stdout.strip()
    try:
        import pinocchio

        info["pinocchio"] = pinocchio.__version__
    except ImportError:
        pass
    return info


# ---------------------------------------------------------------------------
# Rust side
# ---------------------------------------------------------------------------
# Steps run before any measured one (the Kalman banks freeze after ≤ 1650).
WARMUP = 2000


def step_loop(arm: str, stage: str, steps: int, batches: int) -> dict[str, str]:
    out = _run(
        [
            str(STEP_LOOP),
            "--arm",
            arm,
            "--stage",
            stage,
            "--steps",
            str(steps),
            "--batches",
            str(batches),
            "--warmup",
            str(WARMUP),
        ]
    ).stdout
    return {k: v for k, v in re.findall(r"(\w+)=(\S+)", out)}


def callgrind_instructions(arm: str, n1: int, n2: int) -> float | None:
    """Instructions per step: (Ir(n2 steps) − Ir(n1 steps)) / (n2 − n1)."""
    if shutil.which("valgrind") is None:
        return None

    def ir(n: int) -> int:
        r = subprocess.run(
            [
                "valgrind",
                "--tool=callgrind",
                "--callgrind-out-file=/dev/null",
                str(STEP_LOOP),
                "--arm",
                arm,
                "--steps",
                str(n),
                "--batches",
                "1",
                "--warmup",
                str(WARMUP),
            ],
            cwd=ROOT,
            capture_output=True,
            text=True,
        )
        m = re.search(r"Collected\s*:\s*(\d+)", r.stderr)
        if r.returncode != 0 or not m:
            sys.exit(f"compare.py: callgrind failed:\n{r.stderr}")
        return int(m.group(1))

    return (ir(n2) - ir(n1)) / (n2 - n1)


# ---------------------------------------------------------------------------
# Python side
# ---------------------------------------------------------------------------
def per_call(
    fn: Callable[..., object], args: list[tuple[Any, ...]], n: int, batches: int
) -> tuple[float, float]:
    """(median, best) over batches of the mean ns per call of ``fn(*a)``."""
    reps = (n + len(args) - 1) // len(args)
    seq = (args * reps)[:n]
    for a in seq[: min(200, n)]:
        fn(*a)  # warm up
    means = []
    for _ in range(batches):
        t0 = time.perf_counter_ns()
        for a in seq:
            fn(*a)
        means.append((time.perf_counter_ns() - t0) / n)
    return statistics.median(means), min(means)


def per_call_min(fn: Callable[..., object], args: list[tuple[Any, ...]], passes: int) -> float:
    """Median over the inputs of each call's minimum time over ``passes``
    (ns; the timer's own cost, the smallest empty interval, subtracted)."""
    clock = time.perf_counter_ns
    overhead = min(-clock() + clock() for _ in range(1000))
    best = [float("inf")] * len(args)
    for _ in range(passes):
        for k, a in enumerate(args):
            t0 = clock()
            fn(*a)
            best[k] = min(best[k], clock() - t0 - overhead)
    return statistics.median(best)


def inputs(arm: str, n_links: int) -> list[dict[str, np.ndarray]]:
    """The measurements the Rust loop runs (``step_loop --print-sequence``),
    so every implementation gets the same inputs; ``qdd = −2 q̇``, ``ω̇_b``
    and ``v̇`` are the constants of the Rust model-stage loop."""
    text = _run([str(STEP_LOOP), "--arm", arm, "--print-sequence"]).stdout
    n = n_links
    out = []
    for line in text.splitlines():
        v = np.array([float(x) for x in line.split()])
        out.append(
            {
                "position": v[0:3],
                "velocity": v[3:6],
                "euler": v[6:9],
                "body_rate": v[9:12],
                "q": v[12 : 12 + n],
                "qd": v[12 + n : 12 + 2 * n],
                "qdd": -2.0 * v[12 + n : 12 + 2 * n],
                "specific_force": v[12 + 2 * n : 15 + 2 * n],
                "body_rate_dot": np.array([0.1, -0.2, 0.05]),
                "v_dot": np.array([0.0, 0.1, -0.1]),
            }
        )
    return out


def build_pinocchio(data: dict[str, Any]) -> Any:
    """The arm as a Pinocchio model on a fixed base (world = Σ_B), as in
    tests/test_pinocchio.py: revolute-Z joints, joint 1 at the base pose,
    joint j+1 at the constant part of link j's DH transform."""
    import pinocchio as pin

    ref = _load("aerman_reference", ROOT / "tests" / "reference.py")
    arm = data["arm"]
    pm = pin.Model()
    parent = 0
    placement = pin.SE3(
        np.array(arm["base_rotation"], float), np.array(arm["base_position"], float)
    )
    for j, lk in enumerate(arm["links"]):
        jid = pm.addJoint(parent, pin.JointModelRZ(), placement, f"joint{j + 1}")
        dh = lk["dh"]
        t = ref.dh_transform(dh.get("theta_offset", 0.0), dh["d"], dh["a"], dh["alpha"])
        link_in_joint = pin.SE3(t[:3, :3], t[:3, 3])
        body = pin.Inertia(lk["mass"], np.array(lk["com"], float), np.array(lk["inertia"], float))
        pm.appendBodyToJoint(jid, link_in_joint.act(body), pin.SE3.Identity())
        parent, placement = jid, link_in_joint
    return pm


def measure_arm(arm: str, args: argparse.Namespace) -> dict[str, Any]:
    import aerman

    ex = _load("aerman_export_sequence", ROOT / "examples" / "c" / "export_sequence.py")
    ref_mod = _load("aerman_reference", ROOT / "tests" / "reference.py")
    n_rust, b_rust = (5000, 5) if args.quick else (20000, 11)
    n_py, b_py = (1000, 5) if args.quick else (5000, 9)
    res: dict[str, Any] = {"arm": ARMS[arm]}

    def timed(
        key: str, fn: Callable[..., object], fargs: list[tuple[Any, ...]], n: int, b: int
    ) -> None:
        res[key], res[key + "_best"] = per_call(fn, fargs, n, b)

    for stage in ("step", "kinematics_inertia", "kin_inertia_disturbance"):
        r = step_loop(arm, stage, n_rust, b_rust)
        res[f"rust_{stage}_ns"] = float(r["ns_per_call_median"])
        res[f"rust_{stage}_ns_best"] = float(r["ns_per_call_min"])
        res["controller_bytes"] = int(r["controller_bytes"])
    if not args.no_callgrind:
        n1, n2 = (200, 1200) if args.quick else (1000, 6000)
        res["instructions_per_step"] = callgrind_instructions(arm, n1, n2)

    data = tomllib.loads(_run([str(STEP_LOOP), "--arm", arm, "--print-model"]).stdout)
    model = aerman.Model(data, source=f"step_loop --arm {arm}")
    n = model.n_links
    ins = inputs(arm, n)
    # eq21, as the Rust loop (ControllerConfig::default) it is compared with.
    ctrl = aerman.Controller(model, ex.pd_gains(), exact=False)
    sp = np.array([0.0, 0.0, -1.0])

    def step(i: dict[str, Any]) -> Any:
        return ctrl.step(
            i["position"],
            i["velocity"],
            i["euler"],
            i["body_rate"],
            i["q"],
            i["qd"],
            sp,
            0.1,
            specific_force=i["specific_force"],
        )

    for _ in range(WARMUP // len(ins) + 1):
        for i in ins:
            step(i)  # to the converged (frozen-covariance) step
    timed("python_step_ns", step, [(i,) for i in ins], n_py, b_py)
    lists = [({k: v.tolist() for k, v in i.items()},) for i in ins]
    timed("python_step_lists_ns", step, lists, n_py, b_py)
    timed("python_getter_ns", lambda: ctrl.status, [()], n_py, b_py)
    f = np.array([0.3, -0.2, 49.0])
    timed("python_vec3_call_ns", aerman.thrust_attitude, [(f, 0.1)], n_py, b_py)
    res["python_step_overhead_ns"] = res["python_step_ns"] - res["rust_step_ns"]
    res["python_step_overhead_ns_best"] = res["python_step_ns_best"] - res["rust_step_ns_best"]
    # The binding's overhead measured as the worst_case example times the
    # Rust step (robust to this shared machine's load): each call timed
    # alone, its minimum over passes per input, the median over the inputs.
    # The arguments are prebuilt tuples, so the time is the call itself.
    direct = [
        (
            i["position"],
            i["velocity"],
            i["euler"],
            i["body_rate"],
            i["q"],
            i["qd"],
            sp,
            0.1,
            None,
            i["specific_force"],
        )
        for i in ins
    ]
    res["python_step_per_call_ns"] = per_call_min(ctrl.step, direct, 5 if args.quick else 15)

    each = [(i,) for i in ins]

    def inertia_params(i: dict[str, Any]) -> Any:
        return model.inertia_params(i["q"], i["qd"], i["qdd"])

    def disturbance(i: dict[str, Any]) -> Any:
        return model.disturbance(
            i["q"],
            i["qd"],
            i["qdd"],
            i["euler"],
            i["body_rate"],
            i["body_rate_dot"],
            i["v_dot"],
            exact=False,
        )

    timed("python_kin_inertia_ns", inertia_params, each, n_py, b_py)
    timed("python_kin_inertia_dist_ns", disturbance, each, n_py, b_py)

    ref = ref_mod.RefModel.from_dict(data)
    n_np, b_np = (100, 3) if args.quick else (400, 5)

    def ref_state(i: dict[str, Any]) -> Any:
        return ref.state(i["q"], i["qd"], i["qdd"])

    def ref_disturbance(i: dict[str, Any]) -> Any:
        return ref.disturbance(
            i["q"], i["qd"], i["qdd"], i["euler"], i["body_rate"], i["body_rate_dot"], i["v_dot"]
        )

    timed("numpy_kin_inertia_ns", ref_state, each, n_np, b_np)
    timed("numpy_kin_inertia_dist_ns", ref_disturbance, each, n_np, b_np)

    try:
        import pinocchio as pin
    except ImportError:
        pin = None
    if pin is not None:
        pm = build_pinocchio(data)
        pd = pm.createData()

        def four(i: dict[str, Any]) -> None:
            pin.forwardKinematics(pm, pd, i["q"], i["qd"], i["qdd"])
            pin.centerOfMass(pm, pd, i["q"], i["qd"], i["qdd"])
            pin.jacobianCenterOfMass(pm, pd, i["q"])
            pin.crba(pm, pd, i["q"])

        timed("pinocchio_kin_inertia_ns", four, each, n_py, b_py)
    return res


# ---------------------------------------------------------------------------
# report
# ---------------------------------------------------------------------------
def fmt_ns(ns: float | None) -> str:
    if ns is None:
        return "—"
    return f"{ns / 1000:.2f} µs" if ns >= 1000 else f"{ns:.0f} ns"


def table(results: list[dict[str, Any]]) -> str:
    rows = []
    for r in results:
        a = r["arm"]
        rust = r["rust_step_ns"]
        ki, kid = r["rust_kinematics_inertia_ns"], r["rust_kin_inertia_disturbance_ns"]
        spec = [
            ("step", "Rust loop (Controller::step_ref)", "rust_step_ns", rust),
            ("step", "Python aerman.Controller.step", "python_step_ns", rust),
            ("step", "  same, Python lists as arguments", "python_step_lists_ns", rust),
            ("kin+inertia", "Rust loop", "rust_kinematics_inertia_ns", ki),
            ("kin+inertia", "Python aerman.Model.inertia_params", "python_kin_inertia_ns", ki),
            ("kin+inertia", "Pinocchio, 4 calls from Python", "pinocchio_kin_inertia_ns", ki),
            ("kin+inertia", "numpy reference RefModel.state", "numpy_kin_inertia_ns", ki),
            ("kin+inertia+dist", "Rust loop", "rust_kin_inertia_disturbance_ns", kid),
            (
                "kin+inertia+dist",
                "Python aerman.Model.disturbance",
                "python_kin_inertia_dist_ns",
                kid,
            ),
            (
                "kin+inertia+dist",
                "numpy reference RefModel.disturbance",
                "numpy_kin_inertia_dist_ns",
                kid,
            ),
        ]
        rows += [
            (a, part, impl, r.get(key), r.get(key + "_best"), base)
            for part, impl, key, base in spec
        ]
    w = [max(len(str(x[i])) for x in rows) for i in range(3)]
    head = (
        f"{'arm':<{w[0]}}  {'part':<{w[1]}}  {'implementation':<{w[2]}}  "
        f"{'median':>10}  {'best':>10}  {'× Rust':>8}"
    )
    lines = [head, "-" * len(head)]
    for arm, part, impl, ns, best, base in rows:
        ratio = "—" if ns is None else f"{ns / base:.1f}"
        lines.append(
            f"{arm:<{w[0]}}  {part:<{w[1]}}  {impl:<{w[2]}}  {fmt_ns(ns):>10}  "
            f"{fmt_ns(best):>10}  {ratio:>8}"
        )
    return "\n".join(lines)


def verdicts(results: list[dict[str, Any]]) -> list[str]:
    out = []
    for r in results:
        a = r["arm"]
        checks = [
            (
                f"{a}: Rust step median ≤ 1 µs",
                r["rust_step_ns"] <= TARGETS["rust_step_ns"],
                fmt_ns(r["rust_step_ns"]),
            ),
            (
                f"{a}: Python Controller.step ≤ 5 µs",
                r["python_step_ns"] <= TARGETS["python_step_ns"],
                fmt_ns(r["python_step_ns"]),
            ),
            (
                f"{a}: numpy reference (kin+inertia+dist only) ≥ 200 × Rust whole step",
                r["numpy_kin_inertia_dist_ns"] / r["rust_step_ns"] >= TARGETS["numpy_over_rust"],
                f"{r['numpy_kin_inertia_dist_ns'] / r['rust_step_ns']:.0f} ×",
            ),
        ]
        if r.get("instructions_per_step") is not None:
            checks.append(
                (
                    f"{a}: ≤ 10,000 instructions per step",
                    r["instructions_per_step"] <= TARGETS["instructions_per_step"],
                    f"{r['instructions_per_step']:,.0f}",
                )
            )
        if r.get("pinocchio_kin_inertia_ns") is not None:
            checks.append(
                (
                    f"{a}: Rust kin+inertia no slower than Pinocchio's 4 calls",
                    r["rust_kinematics_inertia_ns"] <= r["pinocchio_kin_inertia_ns"],
                    f"{fmt_ns(r['rust_kinematics_inertia_ns'])} vs "
                    f"{fmt_ns(r['pinocchio_kin_inertia_ns'])}",
                )
            )
            checks.append(
                (
                    f"{a}: aerman inertia_params from Python no slower than Pinocchio",
                    r["python_kin_inertia_ns"] <= r["pinocchio_kin_inertia_ns"],
                    f"{fmt_ns(r['python_kin_inertia_ns'])} vs "
                    f"{fmt_ns(r['pinocchio_kin_inertia_ns'])}",
                )
            )
        out += [f"  [{'met ' if ok else 'MISS'}] {name}: {val}" for name, ok, val in checks]
        out.append(
            f"  {a}: Python step = Rust step {fmt_ns(r['rust_step_ns'])} + binding "
            f"{fmt_ns(r['python_step_overhead_ns'])} (a no-argument getter costs "
            f"{fmt_ns(r['python_getter_ns'])}, a call with one (3,) array "
            f"{fmt_ns(r['python_vec3_call_ns'])}; the step converts 7 arrays and returns one)"
        )
    return out


# ---------------------------------------------------------------------------
# firmware-grade targets
# ---------------------------------------------------------------------------
def _kv(out: str) -> dict[str, str]:
    return {k: v for k, v in re.findall(r"(\w+)=(\S+)", out)}


def _loop(binary: Path, arm: str, steps: int, batches: int, warmup: bool = True) -> float:
    """ns per step of the best batch (the least disturbed by other load),
    after ``WARMUP`` untimed steps unless ``warmup`` is false (the 6128c40
    build, which has no such flag and no transient)."""
    cmd = [str(binary), "--arm", arm, "--steps", str(steps), "--batches", str(batches)]
    out = _run(cmd + (["--warmup", str(WARMUP)] if warmup else []))
    return float(_kv(out.stdout)["ns_per_call_min"])


def _callgrind_ir(cmd: list[str], toggle: str | None = None) -> tuple[int, str]:
    """Instructions collected by callgrind (with ``--toggle-collect`` when
    given) and the output file's path (for callgrind_annotate)."""
    out = ROOT / "target" / f"callgrind.{os.getpid()}.{abs(hash(tuple(cmd))) % 10**8}.out"
    vg = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}"]
    if toggle:
        vg.append(f"--toggle-collect={toggle}")
    r = subprocess.run(vg + cmd, cwd=ROOT, capture_output=True, text=True)
    m = re.search(r"Collected\s*:\s*(\d+)", r.stderr)
    if r.returncode != 0 or not m:
        sys.exit(f"compare.py: callgrind failed:\n{r.stderr}")
    return int(m.group(1)), str(out)


def _inclusive(cg_out: str, pattern: str) -> dict[str, int]:
    """Inclusive instruction counts of the functions matching ``pattern``
    (``callgrind_annotate --inclusive=yes``)."""
    r = _run(["callgrind_annotate", "--inclusive=yes", "--threshold=100", cg_out])
    found: dict[str, int] = {}
    for line in r.stdout.splitlines():
        m = re.match(r"\s*([\d,]+)\s+\([^)]*\)\s+\S*?:(\S*" + pattern + r"\S*)", line)
        if m:
            found.setdefault(m.group(2), int(m.group(1).replace(",", "")))
    return found


def ir_per_step(binary: Path, arm: str, n1: int, n2: int) -> float:
    """(Ir(n2 steps) − Ir(n1 steps)) / (n2 − n1) of a step loop binary."""

    def ir(n: int) -> int:
        cmd = [str(binary), "--arm", arm, "--steps", str(n), "--batches", "1"]
        count, out = _callgrind_ir([*cmd, "--warmup", str(WARMUP)])
        Path(out).unlink(missing_ok=True)
        return count

    return (ir(n2) - ir(n1)) / (n2 - n1)


STAGES = [
    ("kinematics_inertia", "DH kinematics + eq15-eq17"),
    ("kalman", "Kalman filter work of the estimator"),
    ("model_accelerations", "coupled dynamics solve"),
    ("disturbance", "eq20/eq21"),
    ("estimator", "whole estimator (contains the four above)"),
    ("allocation", "allocation within the limits"),
    ("allocation_saturated", "allocation, saturated (bounded simplex)"),
    ("step", "whole Controller::step_ref"),
    ("kalman_unfrozen", "transient: Kalman work unfrozen (covariance updated)"),
    ("estimator_transient", "transient: whole estimator at step 101"),
    ("step_transient", "transient: whole Controller::step_ref at step 101"),
]


def stage_costs(arm: str, calls: int, binary: Path = STAGE_COSTS) -> dict[str, float]:
    """Instructions per call of each stage (``stage_costs`` example, or
    ``binary``: ``stage_costs_f32``), the stateful ones after ``WARMUP``
    calls outside the measured functions."""
    cmd = [str(binary), "--arm", arm, "--calls", str(calls), "--warmup", str(WARMUP)]
    _, out = _callgrind_ir(cmd)
    inc = _inclusive(out, "stage_")
    Path(out).unlink(missing_ok=True)
    res: dict[str, float] = {}
    for name, _ in STAGES:
        for fn, count in inc.items():
            if fn.endswith("::stage_" + name):
                res[name] = count / calls
    if {"step", "estimator", "allocation"} <= res.keys():
        res["control_law"] = res["step"] - res["estimator"] - res["allocation"]
    return res


def measure_firmware(args: argparse.Namespace, results: list[dict[str, Any]]) -> dict[str, Any]:
    """Every measurement of the firmware-grade targets, in this one run."""
    fw: dict[str, Any] = {}
    old = args.old_tree / "target" / "release" / "examples" / "step_loop"
    if not old.is_file() and args.old_tree.is_dir() and not args.no_build:
        _run(
            [
                "cargo",
                "build",
                "--release",
                "-p",
                "aerman-benches",
                "--example",
                "step_loop",
                "--manifest-path",
                str(args.old_tree / "Cargo.toml"),
            ]
        )
    fw["old_built"] = old.is_file()
    f32_built = HAS_F32 and STEP_LOOP_F32.is_file()
    fw["f32_built"] = f32_built
    steps, batches, rounds = (5000, 3, 5) if args.quick else (20000, 5, 9)
    # Alternate the builds in one run: per round new, old, f32 on the paper
    # arm; new and f32 on the 7-link arm. Each figure is the best of its
    # batches; the ratio is the median over rounds of the per-round ratios.
    keys = ["paper_new", "paper_old", "paper_f32", "seven_new", "seven_f32"]
    runs: dict[str, list[float]] = {k: [] for k in keys}
    for _ in range(rounds):
        runs["paper_new"].append(_loop(STEP_LOOP, "paper", steps, batches))
        if fw["old_built"]:
            runs["paper_old"].append(_loop(old, "paper", steps, batches, warmup=False))
        if f32_built:
            runs["paper_f32"].append(_loop(STEP_LOOP_F32, "paper", steps, batches))
        runs["seven_new"].append(_loop(STEP_LOOP, "seven", steps, batches))
        if f32_built:
            runs["seven_f32"].append(_loop(STEP_LOOP_F32, "seven", steps, batches))
    for k, v in runs.items():
        fw[k + "_ns"] = statistics.median(v) if v else None
    if fw["old_built"]:
        fw["ratio_new_old"] = statistics.median(
            n / o for n, o in zip(runs["paper_new"], runs["paper_old"], strict=True)
        )
        if f32_built:
            fw["ratio_f32_old"] = statistics.median(
                n / o for n, o in zip(runs["paper_f32"], runs["paper_old"], strict=True)
            )
    wc = _kv(
        _run([str(WORST_CASE), "--arm", "paper", "--passes", "7" if args.quick else "15"]).stdout
    )
    fw["worst_case"] = wc
    wc32: dict[str, str] | None = None
    if HAS_F32 and WORST_CASE_F32.is_file():
        wc32 = _kv(
            _run(
                [str(WORST_CASE_F32), "--arm", "paper", "--passes", "7" if args.quick else "15"]
            ).stdout
        )
    fw["worst_case_f32"] = wc32
    if not args.no_callgrind and shutil.which("valgrind"):
        n1, n2 = (200, 1200) if args.quick else (1000, 6000)
        fw["ir_new"] = next(
            (r.get("instructions_per_step") for r in results if r["arm"] == "paper2"), None
        ) or ir_per_step(STEP_LOOP, "paper", n1, n2)
        if f32_built:
            fw["ir_f32"] = ir_per_step(STEP_LOOP_F32, "paper", n1, n2)
        k = wc["worst_step"]
        fw["ir_worst"], out = _callgrind_ir(
            [str(WORST_CASE), "--arm", "paper", "--only", k], "*measured_step*"
        )
        Path(out).unlink(missing_ok=True)
        if "thaw_step" in wc:
            fw["ir_thaw"], out = _callgrind_ir(
                [str(WORST_CASE), "--arm", "paper", "--only", wc["thaw_step"]], "*measured_step*"
            )
            Path(out).unlink(missing_ok=True)
        if wc32 is not None:
            fw["ir_worst_f32"], out = _callgrind_ir(
                [str(WORST_CASE_F32), "--arm", "paper", "--only", wc32["worst_step"]],
                "*measured_step*",
            )
            Path(out).unlink(missing_ok=True)
            if "thaw_step" in wc32:
                fw["ir_thaw_f32"], out = _callgrind_ir(
                    [str(WORST_CASE_F32), "--arm", "paper", "--only", wc32["thaw_step"]],
                    "*measured_step*",
                )
                Path(out).unlink(missing_ok=True)
        calls = 500 if args.quick else 1000
        fw["stages"] = {a: stage_costs(a, calls) for a in ("paper", "seven")}
        if HAS_F32 and STAGE_COSTS_F32.is_file():
            fw["stages_f32"] = {
                a: stage_costs(a, calls, STAGE_COSTS_F32) for a in ("paper", "seven")
            }
    fw["firmware_rows"] = None
    fpath = ROOT / "benches" / "firmware.py"
    if fpath.is_file():
        mod = _load("aerman_benches_firmware", fpath)
        fw["firmware_rows"] = [
            {"name": r.name, "target": r.target, "f64": r.f64, "f32": r.f32, "ok": r.ok}
            for r in mod.measure()
        ]
    return fw


def _ok(flag: bool | None) -> str:
    return "—" if flag is None else ("met" if flag else "MISS")


def firmware_targets(fw: dict[str, Any], results: list[dict[str, Any]]) -> list[list[str]]:
    """Rows [target, f64, f32, verdict] of the firmware-grade targets."""
    nb = "not built"
    rows: list[list[str]] = []
    want = 500.0 / OLD_STEP_NS
    if fw.get("ratio_new_old") is not None:
        r64 = fw["ratio_new_old"]
        r32 = fw.get("ratio_f32_old")
        rows.append(
            [
                f"nominal step ≤ 0.5 µs, paper "
                f"(× {OLD_COMMIT} ≤ {want:.3f}, its {OLD_STEP_NS:.0f} ns)",
                f"{fmt_ns(fw['paper_new_ns'])} = {r64:.3f} × {fmt_ns(fw['paper_old_ns'])} "
                f"≙ {r64 * OLD_STEP_NS:.0f} ns",
                nb
                if r32 is None
                else f"{fmt_ns(fw['paper_f32_ns'])} = {r32:.3f} × ≙ {r32 * OLD_STEP_NS:.0f} ns",
                _ok(r64 <= want) + ("" if r32 is None else f" / f32 {_ok(r32 <= want)}"),
            ]
        )
    else:
        rows.append(
            [
                f"nominal step ≤ 0.5 µs, paper (× {OLD_COMMIT})",
                f"{fmt_ns(fw['paper_new_ns'])} ({OLD_COMMIT} {nb})",
                nb,
                "—",
            ]
        )
    ir64, ir32 = fw.get("ir_new"), fw.get("ir_f32")
    rows.append(
        [
            "≤ 7,000 instructions per nominal step, paper",
            "—" if ir64 is None else f"{ir64:,.0f}",
            nb if ir32 is None else f"{ir32:,.0f}",
            _ok(None if ir64 is None else ir64 <= 7000)
            + ("" if ir32 is None else f" / f32 {_ok(ir32 <= 7000)}"),
        ]
    )
    s64, s32 = fw.get("seven_new_ns"), fw.get("seven_f32_ns")
    rows.append(
        [
            "7-link arm step ≤ 1 µs",
            fmt_ns(s64),
            nb if s32 is None else fmt_ns(s32),
            _ok(None if s64 is None else s64 <= 1000)
            + ("" if s32 is None else f" / f32 {_ok(s32 <= 1000)}"),
        ]
    )
    wc = fw["worst_case"]
    wc32 = fw.get("worst_case_f32")

    def worst(w: dict[str, str]) -> str:
        return (
            f"max {fmt_ns(float(w['fuzzed_max_ns']))} (step {w['worst_step']}, "
            f"{w['worst_quarter']}) = {float(w['worst_over_nominal_median']):.2f} × "
            f"{fmt_ns(float(w['nominal_p50_ns']))}"
        )

    def pcts(w: dict[str, str], kind: str) -> str:
        out = " / ".join(fmt_ns(float(w[f"{kind}_{p}_ns"])) for p in ("p50", "p99", "max"))
        if kind == "fuzzed":
            out += f" ({w['saturated_steps']} of {w['steps']} saturated)"
        return out

    ratio = float(wc["worst_over_nominal_median"])
    r32 = None if wc32 is None else float(wc32["worst_over_nominal_median"])
    rows.append(
        [
            "worst step ≤ 5 × median (fuzzed saturating, paper, default options)",
            worst(wc),
            nb if wc32 is None else worst(wc32),
            _ok(ratio <= 5.0) + ("" if r32 is None else f" / f32 {_ok(r32 <= 5.0)}"),
        ]
    )
    for kind in ("fuzzed", "nominal"):
        rows.append(
            [
                f"  {kind} p50 / p99 / max per step",
                pcts(wc, kind),
                nb if wc32 is None else pcts(wc32, kind),
                "—",
            ]
        )

    def times_nominal(ir: int, nominal: float | None) -> str:
        return "" if not nominal else f" = {ir / nominal:.2f} × the nominal step's"

    if fw.get("ir_worst") is not None:
        i32 = fw.get("ir_worst_f32")
        rows.append(
            [
                "  worst step's instructions (callgrind)",
                f"{fw['ir_worst']:,} (step {wc['worst_step']})"
                + times_nominal(fw["ir_worst"], ir64),
                nb
                if i32 is None or wc32 is None
                else f"{i32:,} (step {wc32['worst_step']})" + times_nominal(i32, ir32),
                "—",
            ]
        )
    if fw.get("ir_thaw") is not None:
        rows.append(
            [
                "  thaw step's instructions (frozen banks thaw mid-step, saturated)",
                f"{fw['ir_thaw']:,} (step {wc['thaw_step']})" + times_nominal(fw["ir_thaw"], ir64),
                "—"
                if fw.get("ir_thaw_f32") is None or wc32 is None
                else f"{fw['ir_thaw_f32']:,} (step {wc32['thaw_step']})"
                + times_nominal(fw["ir_thaw_f32"], ir32),
                "—",
            ]
        )
    stages32 = fw.get("stages_f32") or {}
    for arm, st in (fw.get("stages") or {}).items():
        st32 = stages32.get(arm, {})
        for name, label in [
            *STAGES,
            ("control_law", "control law = step − estimator − allocation"),
        ]:
            if name in st:
                f32 = f"{st32[name]:,.0f}" if name in st32 else nb
                rows.append(
                    [f"  instructions per stage, {arm}: {label}", f"{st[name]:,.0f}", f32, "—"]
                )
    paper = next((r for r in results if r["arm"] == "paper2"), None)
    if paper is not None:
        # Both from the comparison table's timings: the same inputs, batch
        # means, medians over batches, in this run (a per-call minimum from
        # Python against the Rust example's median is not like for like).
        py, rust = float(paper["python_step_ns"]), float(paper["rust_step_ns"])
        ov = py - rust
        rows.append(
            [
                "Python Controller.step overhead ≤ 0.6 µs over the Rust step, paper",
                f"{fmt_ns(ov)} ({fmt_ns(py)} − {fmt_ns(rust)}: the same inputs, median of "
                "batch means)",
                "n/a (the extension is f64)",
                _ok(ov <= 600.0),
            ]
        )
    if fw.get("firmware_rows") is None:
        rows.append(["f32 numerics, code size, memory (benches/firmware.py)", nb, nb, "—"])
    else:
        for r in fw["firmware_rows"]:
            rows.append(
                [f"{r['name']} ({r['target']})", str(r["f64"]), str(r["f32"]), _ok(r["ok"])]
            )
    return rows


def render(rows: list[list[str]], markdown: bool = False) -> str:
    head = ["target", "f64", "f32", "verdict"]
    if markdown:
        out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        out += ["| " + " | ".join(c.replace("|", "\\|") for c in r) + " |" for r in rows]
        return "\n".join(out)
    w = [max(len(r[i]) for r in [head, *rows]) for i in range(len(head))]
    lines = ["  ".join(c.ljust(w[i]) for i, c in enumerate(head))]
    lines.append("-" * len(lines[0]))
    lines += ["  ".join(c.ljust(w[i]) for i, c in enumerate(r)).rstrip() for r in rows]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer repetitions (noisier)")
    ap.add_argument("--arms", default="paper,seven")
    ap.add_argument("--no-callgrind", action="store_true")
    ap.add_argument(
        "--no-build", action="store_true", help="do not run cargo build for the step_loop example"
    )
    ap.add_argument("--json", type=Path, help="also write the figures as JSON")
    ap.add_argument("--markdown", type=Path, help="also write the targets table as Markdown")
    ap.add_argument(
        "--old-tree",
        type=Path,
        default=ROOT.parent / "old6128",
        help=f"a git worktree of commit {OLD_COMMIT} (its step_loop is built there)",
    )
    args = ap.parse_args(argv)
    arms = [a.strip() for a in args.arms.split(",") if a.strip()]
    bad = [a for a in arms if a not in ARMS]
    if bad:
        ap.error(f"--arms: unknown {bad} (known: {', '.join(ARMS)})")
    if not args.no_build:
        examples = ["step_loop", "worst_case", "stage_costs"] + (
            ["step_loop_f32", "worst_case_f32", "stage_costs_f32"] if HAS_F32 else []
        )
        cmd = ["cargo", "build", "--release", "-p", "aerman-benches"]
        _run(cmd + [a for e in examples for a in ("--example", e)])
    if not STEP_LOOP.is_file():
        sys.exit(
            f"compare.py: {STEP_LOOP} missing (cargo build --release -p aerman-benches "
            "--example step_loop)"
        )
    info = machine()
    results = [measure_arm(a, args) for a in arms]
    print("machine: " + ", ".join(f"{k} {v}" for k, v in info.items()))
    print()
    print(table(results))
    print()
    for r in results:
        ips = r.get("instructions_per_step")
        print(
            f"{r['arm']}: controller state {r['controller_bytes']} bytes"
            + (f", {ips:,.0f} instructions per step (callgrind)" if ips is not None else "")
        )
    print()
    print("targets (docs/benchmarks.md):")
    print("\n".join(verdicts(results)))
    fw = measure_firmware(args, results)
    rows = firmware_targets(fw, results)
    print()
    print("firmware-grade targets (f64 and f32 side by side):")
    print(render(rows))
    if args.markdown:
        args.markdown.write_text(render(rows, markdown=True) + "\n")
    if args.json:
        args.json.write_text(
            json.dumps({"machine": info, "results": results, "firmware": fw}, indent=2)
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
