"""The C ABI (crates/aerman-ffi) from the outside: a C program built with the
system compiler against the release static library replays a recorded
sequence and must match the Python ``aerman.Controller`` to 1e-12; the static
library must not reference an allocator or an unwinder; the core builds as
no_std; unsafe code lives only in the FFI crate.

Needs cargo, make, cc and nm (CI has them; each test skips, naming the
missing tool, where one is absent). The release library is built here with
``cargo build --release -p aerman-ffi`` (a no-op when up to date).
"""

from __future__ import annotations

import platform
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ffi_support import exporter as _exporter
from ffi_support import need as _need
from ffi_support import run as _run

ROOT = Path(__file__).resolve().parents[1]
LIB = ROOT / "target" / "release" / "libaerman_ffi.a"
REPLAY = ROOT / "target" / "c" / "aerman_replay"
SAFE_BITS = (1 << 4) | (1 << 5) | (1 << 6)  # input rejected, gimbal lock, numeric fault
CODE_OK, CODE_SAFE = 0, 7


@pytest.fixture(scope="module")
def static_lib() -> Path:
    _need("cargo")
    _run(["cargo", "build", "--release", "-p", "aerman-ffi"])
    assert LIB.is_file()
    return LIB


@pytest.fixture(scope="module")
def replay(static_lib: Path) -> Path:
    _need("make", "cc")
    _run(["make", "-C", "examples/c"])
    assert REPLAY.is_file()
    return REPLAY


@pytest.mark.parametrize("exact,reject", [(False, False), (True, True)])
def test_c_replay_matches_python_controller(
    replay: Path, tmp_path: Path, exact: bool, reject: bool
) -> None:
    """The C program, fed the exported model, gains, options and 2000
    recorded steps, gives the rotor speeds, status bits, thrust and torque of the
    Python Controller on the same sequence (rtol 1e-12), and the return code
    SAFE_COMMAND exactly where the output is the safe hover command. The
    sequence covers regular steps, steps with rotors at their limits (where
    the allocator amplifies last-bit differences, so both builds must use the
    same libm), and refused and gimbal-locked steps; the
    options cover eq21 and the exact momentum, with and without rejecting
    the unmodelled wrench."""
    ex = _exporter()
    rec = ex.record(steps=2000, seed=3, exact=exact, reject_unmodelled=reject)
    seq = ex.write(rec, tmp_path / "sequence.txt")
    r = subprocess.run([str(replay), str(seq)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    rows = [line.split() for line in r.stdout.splitlines()]
    assert len(rows) == len(rec.steps)

    ctrl = rec.controller()
    statuses: list[int] = []
    codes: list[int] = []
    at_limit: list[int] = []
    for k, (step, row) in enumerate(zip(rec.steps, rows, strict=True)):
        w = ctrl.step(**step.kwargs())
        code, status = int(row[0]), int(row[1])
        w_c = np.array([float(x) for x in row[4:10]])
        thrust_c = float(row[10])
        np.testing.assert_allclose(w_c, w, rtol=1e-12, atol=0, err_msg=f"step {k}")
        assert status == ctrl.status, f"step {k}: status {status} vs {ctrl.status}"
        assert thrust_c == pytest.approx(ctrl.last.thrust, rel=1e-12, abs=0), f"step {k}"
        assert code == (CODE_SAFE if status & SAFE_BITS else CODE_OK), f"step {k}"
        torque_c = np.array([float(x) for x in row[11:14]])
        np.testing.assert_allclose(
            torque_c, ctrl.last.torque, rtol=1e-12, atol=1e-15, err_msg=f"step {k}"
        )
        statuses.append(status)
        codes.append(code)
        at_limit.append(ctrl.last.saturation.rotors_at_limit)
    st = np.array(statuses)
    assert (st == 0).sum() >= 30, "too few nominal steps"
    assert max(at_limit) > 0, "no rotor at a limit: the setpoint jump did not bite"
    assert ((st & (1 << 4)) != 0).sum() == 1
    assert ((st & (1 << 5)) != 0).sum() == 1
    assert codes.count(CODE_SAFE) == 2


def test_c_replay_reports_a_refused_model(replay: Path, tmp_path: Path) -> None:
    """A model with a negative link mass is refused by aerman_controller_init
    with INVALID_MODEL naming the field (AERMAN_FIELD_LINK_MASS) and the link (1)."""
    ex = _exporter()
    rec = ex.record(steps=3)
    text = ex.write(rec, tmp_path / "good.txt").read_text().splitlines()
    links = [i for i, line in enumerate(text) if line.startswith("link ")]
    fields = text[links[1]].split()
    fields[5] = "-0.35"  # link, a, alpha, d, theta_offset, mass
    text[links[1]] = " ".join(fields)
    bad = tmp_path / "bad.txt"
    bad.write_text("\n".join(text) + "\n")
    r = subprocess.run([str(replay), str(bad)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 1
    field = _enum_values("AermanField")["AERMAN_FIELD_LINK_MASS"]
    assert field == 13
    assert f"init refused (invalid model): field {field} link 1 option 0" in r.stderr


def _enum_values(name: str) -> dict[str, int]:
    """The values of the C enum ``name`` of include/aerman.h (cbindgen writes
    the first value and lets C count up from there)."""
    header = (ROOT / "include" / "aerman.h").read_text()
    m = re.search(r"typedef enum \{(.*?)\} " + name + ";", header, re.S)
    assert m, f"enum {name} not in the header"
    body = re.sub(r"/\*.*?\*/", "", m.group(1), flags=re.S)
    values, nxt = {}, 0
    for item in filter(None, (x.strip() for x in body.split(","))):
        key, _, val = (t.strip() for t in item.partition("="))
        nxt = int(val) if val else nxt
        values[key] = nxt
        nxt += 1
    return values


def test_c_replay_reports_a_refused_option(replay: Path, tmp_path: Path) -> None:
    """An option the core refuses (max_tilt = 2 rad, outside (0, 1.5)) stops
    aerman_controller_init with INVALID_CONFIG naming the core's option
    (AERMAN_CONFIG_OPTION_MAX_TILT) and kind (AERMAN_ERROR_KIND_BAD_RANGE),
    no model field and link -1."""
    ex = _exporter()
    text = ex.write(ex.record(steps=3), tmp_path / "good.txt").read_text().splitlines()
    (i,) = [i for i, line in enumerate(text) if line.startswith("config ")]
    fields = text[i].split()
    fields[5] = "2.0"  # config, dt, compensate, exact, reject_unmodelled, max_tilt
    text[i] = " ".join(fields)
    bad = tmp_path / "bad.txt"
    bad.write_text("\n".join(text) + "\n")
    r = subprocess.run([str(replay), str(bad)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 1
    option = _enum_values("AermanConfigOption")["AERMAN_CONFIG_OPTION_MAX_TILT"]
    kind = _enum_values("AermanErrorKind")["AERMAN_ERROR_KIND_BAD_RANGE"]
    assert (option, kind) == (3, 8)  # the core's ConfigOption and ErrorKind
    want = f"init refused (invalid config): field 0 link -1 option {option} kind {kind}"
    assert want in r.stderr


def _net_undefined(lib: Path) -> tuple[set[str], set[str]]:
    """(undefined, defined) symbols of the archive as a whole."""
    cmd = ["nm", "-A"]
    if platform.machine() == "x86_64" and sys.platform.startswith("linux"):
        # Rust objects embed LLVM bitcode; without an explicit target GNU nm
        # hands them to its LTO plugin, which may not read them.
        cmd.append("--target=elf64-x86-64")
    out = _run([*cmd, str(lib)]).stdout
    und: set[str] = set()
    dfn: set[str] = set()
    for line in out.splitlines():
        m = re.match(r"^.*:\s*(?:[0-9a-fA-F]+\s+)?([A-Za-z?-])\s+(\S+)$", line)
        if not m:
            continue
        kind, name = m.groups()
        (und if kind == "U" else dfn).add(name)
    return und - dfn, dfn


def test_static_library_needs_no_allocator_or_unwinder(static_lib: Path) -> None:
    """nm of the release static library: no undefined malloc, calloc,
    realloc, free (or any allocator), no unwinding or C++ runtime symbol;
    what it does need is only libc's memory functions and libm's fmod; and
    it defines every aerman_* function of the header."""
    _need("nm")
    und, dfn = _net_undefined(static_lib)
    forbidden = re.compile(
        r"^(malloc|calloc|realloc|free|posix_memalign|aligned_alloc|"
        r"memalign|__rust_alloc.*|__rust_dealloc|__rust_realloc|"
        r"_Unwind_.*|__gcc_personality.*|rust_eh_personality|__cxa_.*|"
        r"pthread_.*|abort)$"
    )
    bad = sorted(s for s in und if forbidden.match(s))
    assert not bad, f"forbidden undefined symbols: {bad}"
    allowed = {"memcpy", "memmove", "memset", "memcmp", "bcmp", "fmod", "fmodf"}
    assert und <= allowed, f"unexpected undefined symbols: {sorted(und - allowed)}"
    header = (ROOT / "include" / "aerman.h").read_text()
    functions = set(re.findall(r"\b(aerman_[a-z_]+)\(", header))
    assert functions >= {
        "aerman_controller_init",
        "aerman_controller_step",
        "aerman_controller_diagnostics",
        "aerman_config_default",
    }
    assert functions <= dfn, f"not defined: {sorted(functions - dfn)}"


def test_core_builds_no_std_without_nalgebra_std() -> None:
    """aerman-core is #![no_std], builds on its own, and its nalgebra has
    the std feature off (cargo tree)."""
    _need("cargo")
    lib_rs = (ROOT / "crates" / "aerman-core" / "src" / "lib.rs").read_text()
    assert re.search(r"^#!\[no_std\]", lib_rs, re.M)
    _run(["cargo", "build", "-p", "aerman-core"])
    tree = _run(["cargo", "tree", "-p", "aerman-core", "-e", "features", "--prefix", "none"]).stdout
    assert re.search(r'^nalgebra feature "libm"', tree, re.M)
    assert not re.search(r'^nalgebra feature "std"', tree, re.M), tree


def test_core_builds_for_cortex_m() -> None:
    """Where the thumbv7em-none-eabihf target is installed, the core builds
    for it (a target without std: proof that nothing needs std)."""
    _need("cargo", "rustup")
    installed = _run(["rustup", "target", "list", "--installed"]).stdout.split()
    if "thumbv7em-none-eabihf" not in installed:
        pytest.skip("thumbv7em-none-eabihf not installed (rustup target add thumbv7em-none-eabihf)")
    _run(["cargo", "build", "--release", "-p", "aerman-core", "--target", "thumbv7em-none-eabihf"])


def test_unsafe_code_only_in_the_ffi_crate() -> None:
    """No Rust source outside crates/aerman-ffi allows or uses unsafe code,
    and every unsafe block or impl inside it is preceded by a SAFETY comment."""
    sources = [
        p
        for d in ("crates", "benches")
        for p in (ROOT / d).rglob("*.rs")
        if "target" not in p.parts
    ]
    assert sources
    unsafe = re.compile(r"\ballow\s*\(\s*unsafe_code|\bunsafe\s*(\{|fn\b|impl\b|extern\b)")
    ffi = ROOT / "crates" / "aerman-ffi"
    offenders = [
        str(p.relative_to(ROOT))
        for p in sources
        if ffi not in p.parents and unsafe.search(p.read_text())
    ]
    assert not offenders, f"unsafe code outside aerman-ffi: {offenders}"
    undocumented = []
    for p in sources:
        if ffi not in p.parents:
            continue
        lines = p.read_text().splitlines()
        for i, line in enumerate(lines):
            code = line.split("//")[0]
            if re.search(r"\bunsafe\s*(\{|impl\b)", code):
                above = "\n".join(lines[max(0, i - 8) : i + 1])
                if "SAFETY:" not in above:
                    undocumented.append(f"{p.relative_to(ROOT)}:{i + 1}")
    assert not undocumented, f"unsafe without a SAFETY comment: {undocumented}"
