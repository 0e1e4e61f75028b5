#!/usr/bin/env bash
# How often the vehicle's 95% intervals hold the truth, over noise seeds: a skid-pad log
# (3 m/s on the 0.4 rad lock, 4 s) of a car with μ = 0.6 and its chassis 1.5× as heavy,
# fitted with 1 mm of noise added under seeds 1..SEEDS:
#
#   bench/vehicle_coverage.sh [SEEDS]        # default 10; about a minute per seed on 2 cores
#
# Prints each seed's fitted values and intervals, and per key how many intervals held the
# truth. Uses target/release/twinlab (or $TWINLAB).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
twinlab=${TWINLAB:-$root/target/release/twinlab}
seeds=${1:-10}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
pad=(--set speed=3 --set steer=0.4 --set duration=4)
"$twinlab" run vehicle "${pad[@]}" --set friction=0.6 --set physics.chassis_mass_scale=1.5 \
    --csv "$out/log.csv" --out "$out/log.rrd" >/dev/null 2>&1
for ((k = 1; k <= seeds; k++)); do
    "$twinlab" identify vehicle --log "$out/log.csv" "${pad[@]}" --quiet --json \
        --fit friction,physics.chassis_mass_scale --add-noise 0.001 --seed "$k" \
        --out "$out/fit" >"$out/seed$k.json"
done
python3 - "$out" "$seeds" <<'PY'
import json, sys
out, seeds = sys.argv[1], int(sys.argv[2])
truth = {"friction": 0.6, "physics.chassis_mass_scale": 1.5}
held = {k: 0 for k in truth}
for k in range(1, seeds + 1):
    report = json.load(open(f"{out}/seed{k}.json"))
    report = report.get("report", report)
    row = []
    for p in report["parameters"]:
        lo, hi = p["interval"]
        inside = p["identifiable"] and lo <= truth[p["key"]] <= hi
        held[p["key"]] += inside
        row.append(f'{p["key"]} {p["fitted"]:.5f} ({lo:.5f}-{hi:.5f}){"" if inside else " MISS"}')
    print(f"seed {k}: " + ", ".join(row) + f", s2 {report['s2']:.2f}")
for key, n in held.items():
    print(f"{key}: the interval held the truth in {n} of {seeds} fits")
PY
