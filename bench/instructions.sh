#!/usr/bin/env bash
# Instructions per physics step of a robot's closed loop (physics, controller and twin
# bookkeeping; no recording), counted by valgrind's callgrind:
#
#   bench/instructions.sh ROBOT [SHORT LONG] [-- extra twinlab bench arguments]
#
# It runs `twinlab bench ROBOT --no-recorded-run` for SHORT and for LONG simulated seconds
# (default 1 and 3) and divides the difference of the two instruction counts by the
# difference of the two step counts: loading, set-up and exit cancel out. Instruction
# counts do not depend on the machine's load, unlike wall-clock time.
#
# The default build (TWINLAB, default target/release/twinlab) is counted, and in the same
# run the build against the patched Rapier (TWINLAB_PATCHED, default
# target/rapier-patched/release/twinlab, made by bench/rapier-patch/build.sh) when it
# exists, with the change between the two. Needs valgrind (apt-get install valgrind) and a
# release build (cargo build --release --bin twinlab).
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
root=$(dirname "$0")/..
twinlab=${TWINLAB:-$root/target/release/twinlab}
patched=${TWINLAB_PATCHED:-$root/target/rapier-patched/release/twinlab}
work=$(mktemp -d)
exec 3>&2 # errors of a count reach the terminal even where stderr is captured
trap 'rm -rf "$work"' EXIT

count() { # binary duration [args] -> "instructions steps"
    local bin=$1 duration=$2
    shift 2
    valgrind --tool=callgrind --callgrind-out-file="$work/out" \
        "$bin" bench "$robot" --duration "$duration" --no-recorded-run --json "$@" \
        >"$work/json" 2>"$work/log" || { cat "$work/log" >&3; exit 1; }
    local ir steps
    ir=$(awk '/^(summary|totals):/ {print $2; exit}' "$work/out")
    steps=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["physics_steps"])' "$work/json")
    echo "$ir $steps"
}

per_step() { # label binary [args]
    local label=$1 bin=$2
    shift 2
    read -r ir1 n1 < <(count "$bin" "$short" "$@")
    read -r ir2 n2 < <(count "$bin" "$long" "$@")
    python3 - "$robot" "$label" "$ir1" "$n1" "$ir2" "$n2" <<'PY'
import sys
robot, label, ir1, n1, ir2, n2 = sys.argv[1], sys.argv[2], *map(int, sys.argv[3:])
per_step = (ir2 - ir1) / (n2 - n1)
print(f"{robot} ({label}): {per_step / 1e6:.3f} M ({per_step / 1e3:.1f} k) instructions per physics step "
      f"({n1} and {n2} steps: {ir1 / 1e6:.0f} M and {ir2 / 1e6:.0f} M instructions)")
print(f"PER_STEP {per_step}", file=sys.stderr)
PY
}

default=$(per_step "published Rapier" "$twinlab" "$@" 2>"$work/default")
echo "$default"
if [[ -x $patched ]]; then
    with=$(per_step "patched Rapier" "$patched" "$@" 2>"$work/patched")
    echo "$with"
    python3 - "$work/default" "$work/patched" <<'PY'
import sys
a, b = (float(open(p).read().split()[-1]) for p in sys.argv[1:])
print(f"change with the patch: {100 * (b - a) / a:+.1f}%")
PY
fi
