"""The hover experiment of the paper (``aerman.experiments.hover``) flown with
the single-precision core: the C ABI built with ``--features f32``, linked
into a shared library and driven by ctypes through the experiment's own loop
(``hover.fly``, whose ``_core.Controller`` is swapped for the ctypes one).

The ctypes structures are read from the generated headers (include/aerman.h,
include/aerman_f32.h), so they follow the ABI. The same binding over the f64
library must reproduce ``aerman.Controller`` (rtol 1e-12): that checks the
binding, so the f32 flight differs from the f64 one only by the scalar.

Needs cargo and cc (each test skips, naming the missing tool). The test
flies a shortened period (``SHORT`` s); ``python tests/test_f32_hover.py``
flies the full experiment (both periods, 30 s, every variant) and prints the
f64 and f32 statistics side by side.
"""

from __future__ import annotations

import ctypes
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

from ffi_support import need as _need
from ffi_support import run as _run

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "target" / "c"
#: scalar -> (cargo arguments, static library, header)
BUILDS: dict[str, tuple[list[str], Path, Path]] = {
    "f64": ([], ROOT / "target/release/libaerman_ffi.a", ROOT / "include/aerman.h"),
    "f32": (
        ["--features", "f32", "--target-dir", "target/f32"],
        ROOT / "target/f32/release/libaerman_ffi.a",
        ROOT / "include/aerman_f32.h",
    ),
}
SHORT = 4.0  # s per shortened flight (statistics after hover.SETTLE = 2 s)
SATURATED = 1  # AERMAN_STATUS_SATURATED
CODE_OK, CODE_SAFE = 0, 7


def build(scalar: str) -> Path:
    """The release static library of ``scalar`` as a shared library
    ``target/c/libaerman_<scalar>.so`` (rebuilt every call: cargo is a no-op
    when up to date, the link takes well under a second)."""
    args, lib, _ = BUILDS[scalar]
    _run(["cargo", "build", "--release", "-p", "aerman-ffi", *args])
    OUT.mkdir(parents=True, exist_ok=True)
    so = OUT / f"libaerman_{scalar}.so"
    _run(
        [
            "cc",
            "-shared",
            "-o",
            str(so),
            "-Wl,--whole-archive",
            str(lib),
            "-Wl,--no-whole-archive",
            "-lm",
        ]
    )
    return so


# --- ctypes structures from the header ------------------------------------

_SCALARS: dict[str, Any] = {
    "uint32_t": ctypes.c_uint32,
    "int32_t": ctypes.c_int32,
    "uint64_t": ctypes.c_uint64,
}


def structures(header: Path) -> dict[str, Any]:
    """Every ``typedef struct { ... } Name;`` of ``header`` as a ctypes
    Structure (fields ``TYPE name;`` or ``TYPE name[DIM];``, DIM a number or
    a ``#define``), plus ``AermanReal`` and the integer defines."""
    text = header.read_text()
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    defines: dict[str, int] = {}
    for name, value in re.findall(r"#define (AERMAN_\w+) (.+)", text):
        if value.strip().lstrip("-").isdigit():
            defines[name] = int(value)
        elif ratio := re.fullmatch(r"\((\w+) / (\d+)\)", value.strip()):
            defines[name] = defines[ratio.group(1)] // int(ratio.group(2))
    real = re.search(r"typedef (double|float) AermanReal;", text)
    assert real is not None, header
    types: dict[str, Any] = dict(_SCALARS)
    types["AermanReal"] = ctypes.c_double if real.group(1) == "double" else ctypes.c_float
    for body, name in re.findall(r"typedef struct \{(.*?)\} (\w+);", text, flags=re.S):
        fields: list[tuple[str, Any]] = []
        for ty, field, dim in re.findall(r"(\w+) (\w+)(?:\[(\w+)\])?;", body):
            t = types[ty]
            if dim:
                t = t * (int(dim) if dim.isdigit() else defines[dim])
            fields.append((field, t))
        types[name] = type(name, (ctypes.Structure,), {"_fields_": fields})
    types["defines"] = defines
    return types


@dataclass
class Last:
    """What ``hover.fly`` reads of ``Controller.last``."""

    euler_d: np.ndarray
    saturated: bool
    F_dis_hat: np.ndarray
    tau_dis_hat: np.ndarray
    status: int


class CController:
    """``aerman.Controller``'s constructor and ``step`` over the C ABI of one
    library (f64 or f32): the arguments are rounded to the library's scalar
    on the way in."""

    def __init__(
        self,
        lib: ctypes.CDLL,
        types: dict[str, Any],
        model: Any,
        gains: Any,
        dt: float = 0.001,
        compensate: bool = True,
        exact: bool = True,
        reject_unmodelled: bool = False,
        max_tilt: float = 0.6,
        integral_gain: float = 0.2,
        integral_limit: float = 2.0,
        **noise: float,
    ) -> None:
        self.lib, self.t = lib, types
        t = types
        mp = t["AermanModelParams"]()
        m, r = model, model.rotors
        mp.gravity, mp.uav_mass = m.gravity, m.mass_uav
        mp.uav_inertia[:] = np.asarray(m.uav_inertia, float).ravel().tolist()
        mp.rotor_arm_length, mp.rotor_thrust_coeff = r.arm_length, r.thrust_coeff
        mp.rotor_torque_coeff = r.torque_coeff
        mp.rotor_min_speed, mp.rotor_max_speed = r.min_speed, r.max_speed
        mp.rotor_time_constant = m.core.time_constant
        mp.rotor_slew_rate = m.core.slew_rate or 0.0
        mp.base_position[:] = np.asarray(m.base_position, float).tolist()
        mp.base_rotation[:] = np.asarray(m.base_rotation, float).ravel().tolist()
        mp.n_links = m.n_links
        for dst, lk in zip(mp.links, m.links, strict=False):
            dst.a, dst.alpha, dst.d = lk.a, lk.alpha, lk.d
            dst.theta_offset, dst.mass = lk.theta_offset, lk.mass
            dst.com[:] = np.asarray(lk.com, float).tolist()
            dst.inertia[:] = np.asarray(lk.inertia, float).ravel().tolist()
        g = t["AermanGains"]()
        g.k[:] = np.asarray(gains, float).ravel().tolist()
        c = t["AermanConfig"]()
        assert lib.aerman_config_default(ctypes.byref(c)) == CODE_OK
        c.dt, c.compensate, c.exact = dt, int(compensate), int(exact)
        c.reject_unmodelled, c.max_tilt = int(reject_unmodelled), max_tilt
        c.integral_gain, c.integral_limit = integral_gain, integral_limit
        for k, v in noise.items():
            assert hasattr(c.noise, k), k
            setattr(c.noise, k, v)
        self.n = m.n_links
        # The paper's hexarotor (rotor_count 0 = the eq22 layout): 6 of the
        # AERMAN_MAX_ROTORS entries are used.
        self.n_rotors = 6
        assert getattr(m, "n_rotors", 6) == 6, "only the eq22 hexarotor is mapped here"
        self.state = t["AermanController"]()
        err = t["AermanError"]()
        code = lib.aerman_controller_init(
            ctypes.byref(self.state), ctypes.byref(mp), ctypes.byref(g), ctypes.byref(c),
            ctypes.byref(err),
        )  # fmt: skip
        assert code == CODE_OK, (code, err.field, err.link, err.option, err.kind)
        self.last: Last | None = None

    def step(
        self,
        position: Any,
        velocity: Any,
        euler: Any,
        body_rate: Any,
        q: Any,
        qd: Any,
        setpoint_position: Any,
        setpoint_yaw: float,
        qdd: Any = None,
        specific_force: Any = None,
        rotor_speeds: Any = None,
    ) -> np.ndarray:
        t, n = self.t, self.n
        m = t["AermanMeasurement"]()
        m.position[:] = np.asarray(position, float).tolist()
        m.velocity[:] = np.asarray(velocity, float).tolist()
        m.euler[:] = np.asarray(euler, float).tolist()
        m.body_rate[:] = np.asarray(body_rate, float).tolist()
        m.q[:n] = np.asarray(q, float).tolist()
        m.qd[:n] = np.asarray(qd, float).tolist()
        m.n_joints = n
        if qdd is not None:
            m.has_qdd, m.qdd[:n] = 1, np.asarray(qdd, float).tolist()
        if specific_force is not None:
            m.has_specific_force = 1
            m.specific_force[:] = np.asarray(specific_force, float).tolist()
        if rotor_speeds is not None:
            m.has_rotor_speeds = 1
            m.rotor_speeds[: self.n_rotors] = np.asarray(rotor_speeds, float).tolist()
        sp = t["AermanSetpoint"]()
        sp.position[:] = np.asarray(setpoint_position, float).tolist()
        sp.yaw = setpoint_yaw
        out = t["AermanOutput"]()
        code = self.lib.aerman_controller_step(
            ctypes.byref(self.state), ctypes.byref(m), ctypes.byref(sp), ctypes.byref(out)
        )
        assert code in (CODE_OK, CODE_SAFE), code
        d = t["AermanDiagnostics"]()
        assert (
            self.lib.aerman_controller_diagnostics(ctypes.byref(self.state), ctypes.byref(d)) == 0
        )
        self.last = Last(
            euler_d=np.array(d.euler_d[:]),
            saturated=bool(out.status & SATURATED),
            F_dis_hat=np.array(d.f_dis_hat[:]),
            tau_dis_hat=np.array(d.tau_dis_hat[:]),
            status=int(out.status),
        )
        return np.array(out.rotor_speeds[: self.n_rotors])


def controller_factory(scalar: str) -> Any:
    """``aerman._core``'s stand-in for ``hover.fly``: ``Controller`` built on
    the ``scalar`` library."""
    so = build(scalar)
    lib = ctypes.CDLL(str(so))
    types = structures(BUILDS[scalar][2])

    def make(model: Any, gains: Any, **kw: Any) -> CController:
        return CController(lib, types, model, gains, **kw)

    return SimpleNamespace(Controller=make)


def fly_all(
    core: Any, duration: float, periods: tuple[int, ...] = (1, 2)
) -> dict[tuple[int, str], dict[str, Any]]:
    """``hover.fly`` of every variant and period with ``core`` as ``_core``
    (None: the Python extension); the statistics per (period, variant)."""
    from aerman import load_model
    from aerman import trajectories as tr
    from aerman.experiments import hover
    from aerman.synthesis import synthesize

    model = load_model(ROOT / "examples" / "paper_hexarm.toml")
    gains = synthesize(model)
    patched: Any = hover  # the module whose `_core` is swapped
    saved = patched._core
    try:
        if core is not None:
            patched._core = core
        stats = {}
        makers = {1: tr.hover_period1, 2: tr.hover_period2}
        for p in periods:
            traj = makers[p](duration=duration)
            for variant, comp, exact in hover.VARIANTS:
                run = hover.fly(model, gains.K, traj, p, variant, comp, exact, progress=False)
                stats[(p, variant)] = run.stats
    finally:
        patched._core = saved
    return stats


def within(f32: float, f64: float) -> bool:
    """The issue's bound: within 10 % or 0.05 mm of the f64 value, whichever is larger."""
    return abs(f32 - f64) <= max(0.10 * abs(f64), 0.05e-3)


@pytest.fixture(scope="module")
def tools() -> None:
    _need("cargo", "cc")


def test_header_structures_match_the_c_compiler(tools: None, tmp_path: Path) -> None:
    """The ctypes structures read from each header have the sizes and field
    offsets the C compiler gives them (so the parse is right)."""
    for scalar in ("f64", "f32"):
        header = BUILDS[scalar][2]
        types = structures(header)
        names = [
            k for k, v in types.items() if isinstance(v, type) and issubclass(v, ctypes.Structure)
        ]
        assert {"AermanModelParams", "AermanMeasurement", "AermanDiagnostics"} <= set(names)
        lines = [f'#include "{header.name}"', "#include <stdio.h>", "#include <stddef.h>"]
        lines.append("int main(void) {")
        for n in names:
            lines.append(f'printf("{n} %zu\\n", sizeof({n}));')
            for f, _ in types[n]._fields_:
                lines.append(f'printf("{n}.{f} %zu\\n", offsetof({n}, {f}));')
        lines.append("return 0; }")
        src = tmp_path / f"sizes_{scalar}.c"
        src.write_text("\n".join(lines) + "\n")
        exe = tmp_path / f"sizes_{scalar}"
        _run(["cc", "-std=c11", f"-I{ROOT / 'include'}", "-o", str(exe), str(src)])
        got = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout
        for line in got.splitlines():
            key, value = line.split()
            if "." in key:
                n, f = key.split(".")
                assert getattr(types[n], f).offset == int(value), (scalar, key)
            else:
                assert ctypes.sizeof(types[key]) == int(value), (scalar, key)


def test_f64_binding_reproduces_the_python_controller(tools: None) -> None:
    """The ctypes binding over the f64 library flies the shortened hover
    (period 1, every variant) with the statistics of ``aerman.Controller``
    (rtol 1e-9: the two are the same core; the margin only absorbs the
    statistics' summation)."""
    py = fly_all(None, SHORT, periods=(1,))
    c = fly_all(controller_factory("f64"), SHORT, periods=(1,))
    for key, s in py.items():
        for name, v in s.items():
            assert c[key][name] == pytest.approx(v, rel=1e-9, abs=1e-15), (key, name)


def test_f32_hover_within_tolerance_of_f64(tools: None) -> None:
    """The f32 core flies the shortened hover (both periods, every variant)
    with mean absolute errors within 10 % or 0.05 mm of the f64 ones (the
    issue's bound) and completes every flight. Measured: every mean within
    7e-5 relative (5e-9 m) of the f64 one; asserted within 2e-4 relative
    (about 3x the measured worst)."""
    f64 = fly_all(None, SHORT)
    f32 = fly_all(controller_factory("f32"), SHORT)
    for key, s in f64.items():
        assert f32[key]["completed"], key
        for o in ("x", "y", "z", "yaw"):
            a, b = f32[key][f"mean_abs_{o}"], s[f"mean_abs_{o}"]
            assert within(a, b), (key, o, a, b)
            assert abs(a - b) <= 2e-4 * abs(b), (key, o, a, b)


def main() -> int:
    """The full experiment (30 s per period) in f64 and f32, side by side."""
    import time

    t0 = time.perf_counter()
    f64 = fly_all(None, 30.0)
    f32 = fly_all(controller_factory("f32"), 30.0)
    print("| period | variant | output | f64 mean abs | f32 mean abs | rel diff | within |")
    print("|---|---|---|---|---|---|---|")
    ok = True
    for key, s in f64.items():
        for o in ("x", "y", "z", "yaw"):
            a, b = f32[key][f"mean_abs_{o}"], s[f"mean_abs_{o}"]
            w = within(a, b)
            ok &= w
            print(f"| {key[0]} | {key[1]} | {o} | {b:.4e} | {a:.4e} | {(a - b) / b:+.2%} | {w} |")
    print(f"({time.perf_counter() - t0:.0f} s)")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
