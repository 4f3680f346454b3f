#!/usr/bin/env bash
# Runs every test of aerman: Rust (fmt, clippy, unit tests, API docs, no_std
# build) and Python (ruff lint and format, mypy --strict, stubtest of the
# extension's stubs, pytest against the numpy reference, Pinocchio and MuJoCo).
# Sets itself up: creates .venv (or uses $AERMAN_VENV) and installs the
# package with its test extras from this checkout.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV=${AERMAN_VENV:-.venv}
PY=${PYTHON:-python3}

step() { printf '\n== %s ==\n' "$*"; }

step "Rust: format, lints, unit tests"
cargo fmt --all -- --check
cargo clippy --workspace --all-targets -- -D warnings
cargo test --workspace
step "Rust: the core's size-build paths (cfg aerman_size, opt-level s) in f64 and f32 (own target dir)"
cargo test -p aerman-core -p aerman-core-f32 --target-dir target/size-tests \
  --config 'profile.dev.package.aerman-core.opt-level="s"' \
  --config 'profile.dev.package.aerman-core-f32.opt-level="s"'
step "Rust: aerman-core (f64) and its twin aerman-core-f32 build as no_std on their own (and for a Cortex-M4F where that target is installed)"
cargo build -p aerman-core --release
cargo build -p aerman-core-f32 --release
if rustup target list --installed 2>/dev/null | grep -qx thumbv7em-none-eabihf; then
  cargo build -p aerman-core --release --target thumbv7em-none-eabihf
  cargo build -p aerman-core-f32 --release --target thumbv7em-none-eabihf
  cargo build -p aerman-ffi --features f32 --release --target thumbv7em-none-eabihf --target-dir target/f32
else
  echo "thumbv7em-none-eabihf not installed: skipped (rustup target add thumbv7em-none-eabihf)"
fi
step "Rust: API docs of the core (missing_docs denied, warnings are errors)"
RUSTDOCFLAGS="-D warnings" cargo doc -p aerman-core --no-deps
step "Rust: stack budget of one optimised step (release, panic = abort)"
cargo test --release -p aerman-ffi --test stack
step "Rust: the f32 C ABI (aerman-ffi --features f32, include/aerman_f32.h): lints, tests, stack, release library (own target dir)"
cargo clippy -p aerman-ffi --features f32 --all-targets -- -D warnings
cargo test -p aerman-ffi --features f32
cargo test --release -p aerman-ffi --features f32 --target-dir target/f32 --test stack
cargo build --release -p aerman-ffi --features f32 --target-dir target/f32

step "Python: environment ($VENV)"
if [ ! -x "$VENV/bin/python" ]; then
  "$PY" -m venv "$VENV"
fi
"$VENV/bin/python" -m pip install --quiet --upgrade pip
"$VENV/bin/python" -m pip install --quiet ".[test]"

step "Python: lint and format (ruff)"
"$VENV/bin/ruff" check python tests benches scripts examples
"$VENV/bin/ruff" format --check python tests benches scripts examples
step "Python: types (mypy --strict) and the extension's stubs (stubtest)"
"$VENV/bin/mypy"
"$VENV/bin/python" -m mypy.stubtest aerman._core

step "Python: pytest"
"$VENV/bin/python" -m pytest -q "$@"
