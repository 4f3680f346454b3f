#!/usr/bin/env bash
# Runs every test of aerman: Rust (fmt, clippy, unit tests, no_std build) and
# Python (pytest, against the numpy reference, Pinocchio and MuJoCo).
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
step "Rust: aerman-core builds as no_std on its own (and for a Cortex-M4F where that target is installed)"
cargo build -p aerman-core --release
if rustup target list --installed 2>/dev/null | grep -qx thumbv7em-none-eabihf; then
  cargo build -p aerman-core --release --target thumbv7em-none-eabihf
else
  echo "thumbv7em-none-eabihf not installed: skipped (rustup target add thumbv7em-none-eabihf)"
fi
step "Rust: stack budget of one optimised step (release, panic = abort)"
cargo test --release -p aerman-ffi --test stack

step "Python: environment ($VENV)"
if [ ! -x "$VENV/bin/python" ]; then
  "$PY" -m venv "$VENV"
fi
"$VENV/bin/python" -m pip install --quiet --upgrade pip
"$VENV/bin/python" -m pip install --quiet ".[test]"

step "Python: pytest"
"$VENV/bin/python" -m pytest -q "$@"
