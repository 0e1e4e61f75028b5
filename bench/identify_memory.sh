#!/usr/bin/env bash
# Peak resident memory and wall time of `twinlab identify` against the log's length: both
# must grow linearly in the rows (the normal equations are assembled segment by segment and
# each segment's start eliminated, so no Jacobian of the whole log is ever held).
#
#   bench/identify_memory.sh [ROWS…]      # default: 10000 100000 1000000
#
# For each length, `twinlab run cartpole --whole` writes a log of that many control ticks
# (100 Hz, the pole 25% heavier, the default excitation at 3 N), and `twinlab identify
# cartpole` fits the pole's mass to it with 1 mm / 1 mrad of noise added, under
# `/usr/bin/time -v`. Prints per length the fit's peak RSS, wall time, iterations, the wall
# time per iteration per row (flat when time is linear in the rows), and how the fit ended;
# then the ratios of the longest log's figures to the one before it. Uses
# target/release/twinlab (or $TWINLAB). The 1M-row fit takes about 25 minutes on 2 cores.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
twinlab=${TWINLAB:-$root/target/release/twinlab}
lengths=("$@")
[ ${#lengths[@]} -gt 0 ] || lengths=(10000 100000 1000000)
[ -x /usr/bin/time ] || { echo "identify_memory.sh: needs /usr/bin/time (apt-get install time)" >&2; exit 2; }
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
seconds() { awk -F': ' '/Elapsed \(wall clock\)/ {print $2}' "$1" | awk -F: '{s = 0; for (i = 1; i <= NF; i++) s = s * 60 + $i; print s}'; }
printf '| log rows | peak RSS (MB) | wall (s) | iterations | µs per iteration per row | ended |\n'
printf '|---|---|---|---|---|---|\n'
peaks=()
walls=()
for rows in "${lengths[@]}"; do
    duration=$(echo "($rows - 1) / 100" | bc -l)
    "$twinlab" run cartpole --whole --duration "$duration" --set excitation.amplitude=3 \
        --set physics.pole_mass_scale=1.25 --csv "$out/log.csv" --out "$out/log.rrd" \
        >/dev/null 2>"$out/stderr.txt" || { cat "$out/stderr.txt" >&2; exit 1; }
    rm -f "$out/log.rrd"
    /usr/bin/time -v -o "$out/time.txt" "$twinlab" identify cartpole --quiet --log "$out/log.csv" \
        --fit physics.pole_mass_scale --add-noise 1e-3 --set excitation.amplitude=3 \
        --out "$out/fit" >/dev/null 2>"$out/stderr.txt" || { cat "$out/stderr.txt" >&2; exit 1; }
    kb=$(awk -F': ' '/Maximum resident set size/ {print $2}' "$out/time.txt")
    wall=$(seconds "$out/time.txt")
    read -r iterations ended < <(python3 -c '
import json, sys
r = json.load(open(sys.argv[1]))["report"]
t = r["termination"]
print(r["iterations"], t["ended"] + ("/" + t["on"] if "on" in t else ""))
' "$out/fit/identify.json")
    peaks+=("$kb")
    walls+=("$wall")
    printf '| %d | %.0f | %.1f | %d | %.0f | %s |\n' "$((rows))" "$(echo "$kb / 1024" | bc -l)" \
        "$wall" "$iterations" "$(echo "$wall * 1000000 / ($iterations * $rows)" | bc -l)" "$ended"
done
n=${#peaks[@]}
if [ "$n" -ge 2 ]; then
    printf '\n%s rows over %s rows: peak RSS ×%.2f, wall ×%.2f\n' "${lengths[n - 1]}" "${lengths[n - 2]}" \
        "$(echo "${peaks[n - 1]} / ${peaks[n - 2]}" | bc -l)" "$(echo "${walls[n - 1]} / ${walls[n - 2]}" | bc -l)"
fi
