#!/usr/bin/env bash
# Wall time of `twinlab identify` fitting the cart-pole's four keys (pole mass, pole length,
# cart mass, hinge friction) on a 20 s log, on every core of this machine:
#
#   bench/identify_speed.sh [REPEATS]        # default 3
#
# The log is `twinlab run cartpole` on a perturbed physics (pole 1.25× as heavy, 0.9× as
# long) with a ±3 N excitation; the fit adds 1 mm / 1 mrad of noise. Prints each repeat's
# wall time and the median, and the fitted values of the last. Uses
# target/release/twinlab (or $TWINLAB).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
twinlab=${TWINLAB:-$root/target/release/twinlab}
repeats=${1:-3}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
"$twinlab" run cartpole --duration 20 --set excitation.amplitude=3 \
    --set physics.pole_mass_scale=1.25 --set physics.pole_length_scale=0.9 \
    --csv "$out/log.csv" --out "$out/log.rrd" >/dev/null 2>&1
times=()
for ((k = 1; k <= repeats; k++)); do
    started=$(date +%s.%N)
    "$twinlab" identify cartpole --log "$out/log.csv" --quiet --add-noise 0.001 --seed "$k" \
        --set excitation.amplitude=3 --duration 20 \
        --fit physics.pole_mass_scale,physics.pole_length_scale,physics.cart_mass_scale,physics.pole_damping \
        --out "$out/fit" >/dev/null
    t=$(echo "$(date +%s.%N) - $started" | bc)
    times+=("$t")
    printf 'repeat %d: %.2f s\n' "$k" "$t"
done
printf '%s\n' "${times[@]}" | sort -n | awk '{a[NR]=$1} END {printf "median of %d: %.2f s on %s cores (4 keys, 20 s log)\n", NR, a[int((NR+1)/2)], "'"$(nproc)"'"}'
grep -E '^\| `physics' "$out/fit/index.md" | head -4
