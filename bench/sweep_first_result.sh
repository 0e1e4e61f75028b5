#!/usr/bin/env bash
# How soon a large sampled sweep shows its first result, and how much memory it holds then:
#
#   bench/sweep_first_result.sh [POINTS]        # default 1000000
#
# Starts `twinlab sweep cartpole --sample POINTS` over two axes (1 s runs), waits until its
# table has a first row, prints the wall time to it and the process's resident memory,
# then stops the sweep with SIGTERM (it leaves a valid partial shard) and prints what the
# manifest says. Uses target/release/twinlab (or $TWINLAB).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
twinlab=${TWINLAB:-$root/target/release/twinlab}
points=${1:-1000000}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
started=$(date +%s.%N)
"$twinlab" sweep cartpole --sample "$points" --over initial.theta=0..0.3 \
    --over initial.theta_dot=-1..1 --duration 1 --out "$out" >/dev/null 2>"$out/stderr" &
pid=$!
table="$out/cartpole_sweep.csv"
until [[ -f $table ]] && (($(wc -l <"$table") >= 2)); do
    kill -0 "$pid" 2>/dev/null || { cat "$out/stderr" >&2; exit 1; }
    sleep 0.05
done
first=$(echo "$(date +%s.%N) - $started" | bc)
rss=$(ps -o rss= -p "$pid")
kill -TERM "$pid"
wait "$pid" || true
python3 - "$out/manifest.json" "$points" "$first" "$rss" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))
print(f"{sys.argv[2]} sampled points: first row after {float(sys.argv[3]):.2f} s, "
      f"resident memory then {int(sys.argv[4]) / 1024:.0f} MiB; stopped with "
      f"{m['points_done']} done, partial={m['partial']}, {len(m['missing'])} listed missing")
PY
