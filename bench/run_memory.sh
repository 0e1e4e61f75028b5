#!/usr/bin/env bash
# Peak resident memory of `twinlab run` against the simulated duration: memory must stay
# flat in the duration (a run keeps at most 131,072 control ticks in memory, thinned by
# halving past that; the recording streams to its file).
#
#   bench/run_memory.sh [ROBOT] [DURATION…]      # default: ballbot 60 600 3600
#
# Runs the robot's default scenario over each duration under `/usr/bin/time -v`, with its
# recording and CSV written to a scratch directory, and prints each run's peak RSS, wall
# time and recording size, then the ratio of the last peak to the one before it. Uses
# target/release/twinlab (or $TWINLAB).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
twinlab=${TWINLAB:-$root/target/release/twinlab}
robot=${1:-ballbot}
shift || true
durations=("$@")
[ ${#durations[@]} -gt 0 ] || durations=(60 600 3600)
[ -x /usr/bin/time ] || { echo "run_memory.sh: needs /usr/bin/time (apt-get install time)" >&2; exit 2; }
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
printf '| %s, simulated s | peak RSS (MB) | wall (s) | recording (MB) | CSV rows |\n|---|---|---|---|---|\n' "$robot"
peaks=()
for d in "${durations[@]}"; do
    /usr/bin/time -v -o "$out/time.txt" "$twinlab" run "$robot" --duration "$d" \
        --out "$out/run.rrd" --csv "$out/run.csv" >/dev/null 2>"$out/stderr.txt" \
        || { cat "$out/stderr.txt" >&2; exit 1; }
    kb=$(awk -F': ' '/Maximum resident set size/ {print $2}' "$out/time.txt")
    wall=$(awk -F': ' '/Elapsed \(wall clock\)/ {print $2}' "$out/time.txt" \
        | awk -F: '{s = 0; for (i = 1; i <= NF; i++) s = s * 60 + $i; print s}')
    rrd=$(stat -c %s "$out/run.rrd")
    rows=$(($(wc -l <"$out/run.csv") - 1))
    peaks+=("$kb")
    printf '| %s | %.0f | %.1f | %.1f | %d |\n' "$d" "$(echo "$kb / 1024" | bc -l)" "$wall" \
        "$(echo "$rrd / 1048576" | bc -l)" "$rows"
done
n=${#peaks[@]}
if [ "$n" -ge 2 ]; then
    printf '\npeak RSS at %s s over peak RSS at %s s: %.3f\n' "${durations[n - 1]}" \
        "${durations[n - 2]}" "$(echo "${peaks[n - 1]} / ${peaks[n - 2]}" | bc -l)"
fi
