#!/usr/bin/env bash
# Every test of the project: the Rust workspace's, then the Python package's. The Python
# package is built from python/ by maturin into a venv made here (target/python-venv),
# with pytest, Gymnasium, python-control, pandas and numpy from PyPI.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --release --workspace
venv="${TWINLAB_TEST_VENV:-target/python-venv}"
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
fi
"$venv/bin/pip" install --quiet --upgrade pip
"$venv/bin/pip" install --quiet "./python[test]"
"$venv/bin/python" -m pytest -q python/tests
