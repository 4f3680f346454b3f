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
step "Rust: aerman-core builds as no_std on its own"
cargo build -p aerman-core --release

step "Python: environment ($VENV)"
if [ ! -x "$VENV/bin/python" ]; then
  "$PY" -m venv "$VENV"
fi
"$VENV/bin/python" -m pip install --quiet --upgrade pip
"$VENV/bin/python" -m pip install --quiet ".[test]"

step "Python: pytest"
"$VENV/bin/python" -m pytest -q "$@"
