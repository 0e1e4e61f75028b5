#!/usr/bin/env bash
# Instructions per physics step of a robot's closed loop (physics, controller and twin
# bookkeeping; no recording), counted by valgrind's callgrind:
#
#   bench/instructions.sh ROBOT [SHORT LONG] [-- extra twinlab bench arguments]
#
# It runs `twinlab bench ROBOT --no-recorded-run` for SHORT and for LONG simulated seconds
# (default 1 and 3) and divides the difference of the two instruction counts by the
# difference of the two step counts: loading, set-up and exit cancel out. Instruction
# counts do not depend on the machine's load, unlike wall-clock time. Needs valgrind
# (apt-get install valgrind) and a release build (cargo build --release --bin twinlab);
# TWINLAB names another binary.
set -euo pipefail
robot=${1:?usage: bench/instructions.sh ROBOT [SHORT LONG] [-- args]}
shift
short=1
long=3
if [[ $# -ge 2 && $1 != "--" ]]; then
    short=$1
    long=$2
    shift 2
fi
[[ ${1:-} == "--" ]] && shift
twinlab=${TWINLAB:-$(dirname "$0")/../target/release/twinlab}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

count() { # duration [args] -> "instructions steps"
    local duration=$1
    shift
    valgrind --tool=callgrind --callgrind-out-file="$work/out" \
        "$twinlab" bench "$robot" --duration "$duration" --no-recorded-run --json "$@" \
        >"$work/json" 2>"$work/log" || { cat "$work/log" >&2; exit 1; }
    local ir steps
    ir=$(awk '/^(summary|totals):/ {print $2; exit}' "$work/out")
    steps=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["physics_steps"])' "$work/json")
    echo "$ir $steps"
}

read -r ir1 n1 < <(count "$short" "$@")
read -r ir2 n2 < <(count "$long" "$@")
python3 - "$robot" "$ir1" "$n1" "$ir2" "$n2" <<'EOF'
import sys
robot, ir1, n1, ir2, n2 = sys.argv[1], *map(int, sys.argv[2:])
per_step = (ir2 - ir1) / (n2 - n1)
print(f"{robot}: {per_step / 1e6:.3f} M ({per_step / 1e3:.1f} k) instructions per physics step "
      f"({n1} and {n2} steps: {ir1 / 1e6:.0f} M and {ir2 / 1e6:.0f} M instructions)")
EOF
