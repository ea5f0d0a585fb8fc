#!/usr/bin/env bash
# Live-view benchmark: does the bridge slow a lockstep run? (docs/BENCHMARKS.md, "Live view")
#
# Runs the real processes (sim-server, wind-node, controller-node; all on a loopback Zenoh router) in three
# set-ups, alternating them REPS times so that background load hits all alike:
#   none   — no bridge;
#   bridge — the live bridge on, no viewer connected (it still builds the scene and publishes viz/** on Zenoh);
#   lean   — the live bridge serving only plant/state and sim/* (--topics), no viewer;
#   slow   — the live bridge on with a slow viewer (examples/slow_viewer: subscribes to every channel, reads one
#            message per second).
# Prints sim-server's exchanges per second (its final status, timing.exchanges_per_s) per run and the medians.
#
# Build first: cargo build --release -p hmc-sim-server -p hmc-wind-node -p hmc-controller-node \
#              -p hmc-live-bridge --bins --examples
# Usage: recordings/live-bridge/bench/live_view_bench.sh [DURATION_S=60] [REPS=5]
set -euo pipefail
DUR=${1:-60}
REPS=${2:-5}
T=${CARGO_TARGET_DIR:-$(cd "$(dirname "$0")/../../.." && pwd)/target}/release
WORK=$(mktemp -d /tmp/hmc-live-bench.XXXXXX)
PIDS=()
cleanup() { for p in "${PIDS[@]:-}"; do kill "$p" 2>/dev/null || true; done; }
trap cleanup EXIT

one() { # $1 = mode, $2 = rep
  local mode=$1 rep=$2 zp=$((17900 + RANDOM % 500)) wp=$((18500 + RANDOM % 500)) run="bench$rep$mode"
  local common=(--endpoint "tcp/127.0.0.1:$zp" --run "$run" --log warn)
  local req=()
  [[ $mode != none ]] && req=(--require live-bridge)
  PIDS=()
  "$T/sim-server" "${common[@]}" --set "run.duration=$DUR" "${req[@]}" --summary-json "$WORK/$run.json" \
    > "$WORK/$run.sim.log" 2>&1 &
  local sim=$!
  sleep 0.3
  "$T/wind-node" "${common[@]}" > "$WORK/$run.wind.log" 2>&1 & PIDS+=($!)
  "$T/controller-node" "${common[@]}" > "$WORK/$run.ctl.log" 2>&1 & PIDS+=($!)
  if [[ $mode != none ]]; then
    local sel=()
    [[ $mode == lean ]] && sel=(--topics plant/state --topics 'sim/*')
    "$T/live-bridge" "${common[@]}" --port "$wp" --exit-with-run "${sel[@]}" > "$WORK/$run.bridge.log" 2>&1 & PIDS+=($!)
  fi
  if [[ $mode == slow ]]; then
    "$T/examples/slow_viewer" --port "$wp" --delay-ms 1000 > "$WORK/$run.viewer.log" 2>&1 & PIDS+=($!)
    sleep 0.5
  fi
  wait "$sim" || { echo "sim-server failed ($mode $rep), see $WORK/$run.sim.log" >&2; return 1; }
  cleanup
  wait 2>/dev/null || true
  python3 -c "import json,sys; print('%.1f' % json.load(open(sys.argv[1]))['timing']['exchanges_per_s'])" "$WORK/$run.json"
}

declare -A R
for rep in $(seq 1 "$REPS"); do
  for mode in none bridge lean slow; do
    v=$(one "$mode" "$rep")
    R[$mode]="${R[$mode]:-} $v"
    echo "rep $rep $mode: $v exchanges/s"
  done
done
echo
for mode in none bridge lean slow; do
  echo "$mode: ${R[$mode]} -> median $(printf '%s\n' ${R[$mode]} | sort -n | awk '{a[NR]=$1} END {print (NR%2)?a[(NR+1)/2]:(a[NR/2]+a[NR/2+1])/2}')"
done
echo "logs in $WORK"
