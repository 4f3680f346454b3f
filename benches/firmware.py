"""Code size and memory of the C ABI (crates/aerman-ffi) for firmware, f64 and
f32 side by side: on the x86_64 host as a proxy and, where the Rust target
``thumbv7em-none-eabihf`` (Cortex-M4F/M7) is installed, the code size of a
real Cortex-M build (size only: no chip runs it here).

    python benches/firmware.py

For each scalar and each ``opt-level`` ("s" and 3) the release static
library is built in its own target directory
(``CARGO_PROFILE_RELEASE_OPT_LEVEL=<o> cargo build --release -p aerman-ffi
[--features f32] --target-dir target/size-<o>-<scalar>``). At "s" the core's
build script sets the cfg ``aerman_size`` (its size-first choices: kernels
out of line, one copy of a loop body; the same values); at 3 they are
inlined, as in the benches and the Python extension. Then:

* library ``.text``: the sum of the ``.text*`` sections of every member of
  ``libaerman_ffi.a`` (``size -A``), i.e. everything it contains, used or not
  (core, compiler_builtins and libm included);
* step ``.text``: what a firmware links for the step alone. A C program whose
  ``main`` calls only ``aerman_controller_step`` is linked against the
  library with ``-ffunction-sections -Wl,--gc-sections``; its ``.text``
  minus that of the same program without the call is the code reachable from
  ``aerman_controller_step`` (with fat LTO most of the step is inlined into
  that one symbol; ``nm --size-sort`` lists the rest, the largest shown);
* the controller state (``size_of`` of the Rust state, and the
  caller-allocated ``AERMAN_CONTROLLER_SIZE``) from
  ``cargo test -p aerman-ffi --test sizes``;
* the peak stack of one step from ``cargo test --release -p aerman-ffi --test
  stack`` (stack painting, x86_64, opt-level 3 only);
* with ``thumbv7em-none-eabihf`` installed (``rustup target add``), the step
  ``.text`` of the Cortex-M build: the library linked by the toolchain's
  ``rust-lld`` with ``--gc-sections`` and ``aerman_controller_step`` as the
  entry point, measured with ``llvm-size`` or ``size``. A symbol left
  unresolved would not be counted; none is: the ``__aeabi_memcpy``/
  ``__aeabi_memclr`` the step calls come with the library's
  ``compiler_builtins`` and count (about 1.1 KiB; a firmware linking newlib
  may use newlib's instead).

``measure()`` returns the rows for ``benches/compare.py``; run as a script it
prints them as a table.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCALARS = ("f64", "f32")
OPT_LEVELS = ("s", "3")
STEP_BUDGET = 48 * 1024  # bytes of step code, f32
STATE_BUDGET = 8 * 1024  # bytes of controller state, f32
PROXY = "x86_64 host proxy"


@dataclass
class Row:
    """One line of the table: a figure for f64 and f32 against its target."""

    name: str
    target: str
    f64: str
    f32: str
    ok: bool | None


def _run(cmd: list[str], env: dict[str, str] | None = None) -> str:
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, env=env)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{r.stdout}\n{r.stderr}")
    return r.stdout + r.stderr


THUMB = "thumbv7em-none-eabihf"


def _features(scalar: str) -> list[str]:
    return ["--features", "f32"] if scalar == "f32" else []


def build(scalar: str, opt: str, triple: str | None = None) -> Path:
    """The release static library of ``scalar`` at ``opt-level = opt`` (for
    the host, or for ``triple``)."""
    target = ROOT / "target" / f"size-{opt}-{scalar}"
    env = dict(os.environ, CARGO_PROFILE_RELEASE_OPT_LEVEL=opt)
    cmd = ["cargo", "build", "--release", "-p", "aerman-ffi", *_features(scalar)]
    cross = ["--target", triple] if triple else []
    _run([*cmd, *cross, "--target-dir", str(target)], env=env)
    return target / (triple or "") / "release" / "libaerman_ffi.a"


def _rust_lld() -> Path | None:
    """The linker shipped with the active Rust toolchain, if any."""
    sysroot = _run(["rustc", "--print", "sysroot"]).strip()
    found = sorted(Path(sysroot).glob("lib/rustlib/*/bin/rust-lld"))
    return found[0] if found else None


def thumb_available() -> bool:
    """``thumbv7em-none-eabihf`` is installed and ``rust-lld`` exists."""
    if shutil.which("rustup") is None or _rust_lld() is None:
        return False
    return THUMB in _run(["rustup", "target", "list", "--installed"]).split()


def thumb_step_text(lib: Path) -> int:
    """``.text`` bytes reachable from ``aerman_controller_step`` in a
    Cortex-M library (rust-lld, ``--gc-sections``, the step as entry)."""
    lld = _rust_lld()
    assert lld is not None
    with tempfile.TemporaryDirectory() as tmp:
        elf = Path(tmp) / "step.elf"
        entry = "aerman_controller_step"
        flags = ["-flavor", "gnu", "--gc-sections", "-e", entry, "-u", entry]
        _run([str(lld), *flags, "--unresolved-symbols=ignore-all", "-o", str(elf), str(lib)])
        size = shutil.which("llvm-size") or "size"
        out = _run([size, "-A", str(elf)])
    m = re.search(r"^\.text\s+(\d+)", out, flags=re.MULTILINE)
    assert m is not None, out
    return int(m.group(1))


def library_text(lib: Path) -> int:
    """Bytes of ``.text*`` over every member of the archive (``size -A``)."""
    out = _run(["size", "-A", str(lib)])
    return sum(int(m.group(1)) for m in re.finditer(r"^\.text\S*\s+(\d+)", out, flags=re.MULTILINE))


_MAIN = """
#include "{header}"
int main(int argc, char **argv) {{
    (void)argv;
#ifdef CALL_STEP
    static AermanController c;
    static AermanMeasurement m;
    static AermanSetpoint s;
    static AermanOutput o;
    return (int)aerman_controller_step(&c, &m, &s, &o) + argc;
#else
    return argc;
#endif
}}
"""


def _text_of(exe: Path) -> int:
    out = _run(["size", "-A", str(exe)])
    m = re.search(r"^\.text\s+(\d+)", out, flags=re.MULTILINE)
    assert m is not None, out
    return int(m.group(1))


def step_text(lib: Path, scalar: str) -> tuple[int, list[tuple[str, int]]]:
    """Bytes of ``.text`` that linking ``aerman_controller_step`` adds to a C
    program, and the largest symbols it pulls in (``nm --size-sort``)."""
    header = "aerman_f32.h" if scalar == "f32" else "aerman.h"
    with tempfile.TemporaryDirectory() as tmp:
        src = Path(tmp) / "main.c"
        src.write_text(_MAIN.format(header=header))
        sizes = []
        for define in ([], ["-DCALL_STEP"]):
            exe = Path(tmp) / f"main{len(define)}"
            cc = ["cc", "-std=c11", "-Os", "-ffunction-sections", f"-I{ROOT / 'include'}"]
            _run([*cc, *define, "-o", str(exe), str(src), str(lib), "-lm", "-Wl,--gc-sections"])
            sizes.append(_text_of(exe))
        nm = _run(["nm", "--size-sort", "-S", "--radix=d", "-C", str(exe)])
    syms = []
    for line in nm.splitlines():
        parts = line.split(maxsplit=3)
        if len(parts) == 4 and parts[2] in "tTwW":
            syms.append((parts[3], int(parts[1])))
    syms.sort(key=lambda s: -s[1])
    return sizes[1] - sizes[0], syms[:5]


def state_bytes(scalar: str) -> tuple[int, int]:
    """(size_of the Rust state, AERMAN_CONTROLLER_SIZE) of ``scalar``."""
    cmd = ["cargo", "test", "-p", "aerman-ffi", *_features(scalar), "--test", "sizes"]
    out = _run([*cmd, "--", "--nocapture"])
    m = re.search(r"state_bytes=(\d+) buffer_bytes=(\d+)", out)
    assert m is not None, out
    return int(m.group(1)), int(m.group(2))


def peak_stack(scalar: str) -> int:
    """Peak stack (bytes) of one optimised step, the larger of both arms."""
    target = ["--target-dir", "target/f32"] if scalar == "f32" else []
    cmd = ["cargo", "test", "--release", "-p", "aerman-ffi", *_features(scalar), *target]
    out = _run([*cmd, "--test", "stack", "--", "--nocapture"])
    peaks = [int(v) for v in re.findall(r"peak stack of one step, \d+ links: (\d+) bytes", out)]
    assert peaks, out
    return max(peaks)


def _kib(n: int) -> str:
    return f"{n / 1024:.1f} KiB"


def measure() -> list[Row]:
    """Every row, f64 and f32 (builds what it needs; minutes the first time)."""
    for tool in ("cargo", "cc", "size", "nm"):
        if shutil.which(tool) is None:
            raise RuntimeError(f"{tool} not found on PATH")
    rows: list[Row] = []
    # The step-code budget is a firmware's, so it is judged on the size build
    # (opt-level "s", the cfg `aerman_size`) of the chip's own target where
    # that target is installed: Thumb-2 code is denser than x86_64's, and the
    # host figure is then only a proxy. Without the target the host's size
    # build is judged. Opt-level 3 is the speed build (the benches' timings):
    # its sizes are shown, not judged.
    thumb_ok = thumb_available()

    def judged(opt: str, cortex: bool) -> bool:
        return opt == "s" and cortex == thumb_ok

    for opt in OPT_LEVELS:
        step: dict[str, int] = {}
        lib: dict[str, int] = {}
        for scalar in SCALARS:
            a = build(scalar, opt)
            lib[scalar] = library_text(a)
            step[scalar], _ = step_text(a, scalar)
        rows.append(
            Row(
                f"step .text, opt-level {opt} ({PROXY})",
                "≤ 48 KiB in f32" if judged(opt, False) else "-",
                _kib(step["f64"]),
                _kib(step["f32"]),
                step["f32"] <= STEP_BUDGET if judged(opt, False) else None,
            )
        )
        rows.append(
            Row(
                f"libaerman_ffi.a .text, opt-level {opt} ({PROXY})",
                "-",
                _kib(lib["f64"]),
                _kib(lib["f32"]),
                None,
            )
        )
    if thumb_ok:
        for opt in OPT_LEVELS:
            thumb = {s: thumb_step_text(build(s, opt, THUMB)) for s in SCALARS}
            rows.append(
                Row(
                    f"step .text, opt-level {opt} ({THUMB}, Cortex-M build)",
                    "≤ 48 KiB in f32" if judged(opt, True) else "-",
                    _kib(thumb["f64"]),
                    _kib(thumb["f32"]),
                    thumb["f32"] <= STEP_BUDGET if judged(opt, True) else None,
                )
            )
    state = {s: state_bytes(s) for s in SCALARS}
    rows.append(
        Row(
            "controller state, size_of (bytes)",
            "≤ 8 KiB in f32",
            f"{state['f64'][0]:,}",
            f"{state['f32'][0]:,}",
            state["f32"][0] <= STATE_BUDGET,
        )
    )
    rows.append(
        Row(
            "AERMAN_CONTROLLER_SIZE, caller's buffer (bytes)",
            "≤ 8 KiB in f32",
            f"{state['f64'][1]:,}",
            f"{state['f32'][1]:,}",
            state["f32"][1] <= STATE_BUDGET,
        )
    )
    stack = {s: peak_stack(s) for s in SCALARS}
    rows.append(
        Row(
            f"peak stack of one step, opt-level 3 ({PROXY}, bytes)",
            "-",
            f"{stack['f64']:,}",
            f"{stack['f32']:,}",
            None,
        )
    )
    return rows


def main() -> int:
    rows = measure()
    print("| figure | target | f64 | f32 | ok |")
    print("|---|---|---|---|---|")
    for r in rows:
        ok = "-" if r.ok is None else ("pass" if r.ok else "miss")
        print(f"| {r.name} | {r.target} | {r.f64} | {r.f32} | {ok} |")
    for scalar in SCALARS:
        a = ROOT / "target" / f"size-s-{scalar}" / "release" / "libaerman_ffi.a"
        _, syms = step_text(a, scalar)
        top = ", ".join(f"{n} {s:,} B" for n, s in syms)
        print(f"\nlargest symbols linked for the step ({scalar}, opt-level s): {top}")
    return 0 if all(r.ok is not False for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
