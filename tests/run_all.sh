#!/usr/bin/env bash
# Every test of the project: the Rust workspace's, then the Python package's. The Python
# package is built from python/ by maturin (into the workspace's target directory, the same
# release profile and features as the Rust tests, so nothing is compiled twice) into a venv
# made here (target/python-venv), with pytest, Gymnasium, python-control, pandas, MuJoCo and numpy
# from PyPI. Each stage's wall time goes to $TWINLAB_STAGE_TIMES when it is set (CI).
set -euo pipefail
cd "$(dirname "$0")/.."
stage() {
    local name=$1 start
    shift
    start=$(date +%s)
    "$@"
    if [ -n "${TWINLAB_STAGE_TIMES:-}" ]; then
        printf '%-28s %5d s\n' "$name" $(($(date +%s) - start)) >>"$TWINLAB_STAGE_TIMES"
    fi
}
stage "Rust tests" cargo test --release --workspace
venv="${TWINLAB_TEST_VENV:-target/python-venv}"
wheel() {
    if [ ! -x "$venv/bin/python" ]; then
        python3 -m venv "$venv"
    fi
    "$venv/bin/pip" install --quiet --upgrade pip
    "$venv/bin/pip" install --quiet "./python[test]"
}
stage "wheel" wheel
stage "Python tests" "$venv/bin/python" -m pytest -q python/tests
