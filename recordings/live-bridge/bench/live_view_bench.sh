#!/usr/bin/env bash
# Live-view benchmark: does the live view slow a lockstep run? (docs/BENCHMARKS.md, "Live view")
#
# Runs the real processes (sim-server, wind-node, controller-node, the recorder; all on a loopback Zenoh
# router) in several set-ups, alternating them REPS times so that background load hits all alike:
#   rec      — the recorder alone (`hmc recorder`), what `hmc run` starts: the baseline;
#   live     — the recorder with the live view (`hmc recorder --live`, what `hmc run --live` starts), no viewer
#              (it still builds the scene every 0.05 s of sim time and records it);
#   norec    — the recorder with the live view but without the recorded scene (--live-no-record-viz), no viewer;
#   slow     — the recorder with the live view and a slow viewer (examples/slow_viewer: subscribes to every
#              channel, then reads one message per second);
#   bridge   — (only with MODES containing it) the recorder plus the stand-alone bridge process (`hmc bridge`),
#              no viewer: the session-1 design, for comparison.
# Prints sim-server's exchanges per second (its final status, timing.exchanges_per_s) per run and the medians.
#
# Build first: cargo build --release --workspace --all-targets (the `hmc` binary and the slow_viewer example)
# Usage: recordings/live-bridge/bench/live_view_bench.sh [DURATION_S=60] [REPS=5] [MODES="rec live slow"]
set -euo pipefail
DUR=${1:-60}
REPS=${2:-5}
MODES=${3:-rec live slow}
T=${CARGO_TARGET_DIR:-$(cd "$(dirname "$0")/../../.." && pwd)/target}/release
WORK=$(mktemp -d /tmp/hmc-live-bench.XXXXXX)
PIDS=()
cleanup() { for p in "${PIDS[@]:-}"; do kill "$p" 2>/dev/null || true; done; }
trap cleanup EXIT

one() { # $1 = mode, $2 = rep
  local mode=$1 rep=$2 zp=$((17900 + RANDOM % 500)) wp=$((18500 + RANDOM % 500)) run="bench$rep$mode"
  local common=(--endpoint "tcp/127.0.0.1:$zp" --run "$run" --log warn)
  local req=(--require recorder)
  [[ $mode == bridge ]] && req+=(--require live-bridge)
  PIDS=()
  "$T/hmc" sim-server "${common[@]}" --set "run.duration=$DUR" "${req[@]}" --summary-json "$WORK/$run.json" \
    > "$WORK/$run.sim.log" 2>&1 &
  local sim=$!
  sleep 0.3
  "$T/hmc" wind-node "${common[@]}" > "$WORK/$run.wind.log" 2>&1 & PIDS+=($!)
  "$T/hmc" controller-node "${common[@]}" > "$WORK/$run.ctl.log" 2>&1 & PIDS+=($!)
  local live=()
  [[ $mode == live || $mode == slow ]] && live=(--live --live-port "$wp")
  [[ $mode == norec ]] && live=(--live --live-port "$wp" --live-no-record-viz)
  "$T/hmc" recorder "${common[@]}" -o "$WORK/$run.mcap" "${live[@]}" > "$WORK/$run.rec.log" 2>&1 & PIDS+=($!)
  if [[ $mode == bridge ]]; then
    "$T/hmc" bridge "${common[@]}" --port "$wp" --exit-with-run > "$WORK/$run.bridge.log" 2>&1 & PIDS+=($!)
  fi
  if [[ $mode == slow ]]; then
    "$T/examples/slow_viewer" --port "$wp" --delay-ms 1000 > "$WORK/$run.viewer.log" 2>&1 & PIDS+=($!)
    sleep 0.5
  fi
  wait "$sim" || { echo "sim-server failed ($mode $rep), see $WORK/$run.sim.log" >&2; return 1; }
  sleep 1.5 # the recorder drains for 1 s and closes the file
  cleanup
  wait 2>/dev/null || true
  rm -f "$WORK/$run.mcap"
  python3 -c "import json,sys; print('%.1f' % json.load(open(sys.argv[1]))['timing']['exchanges_per_s'])" "$WORK/$run.json"
}

declare -A R
for rep in $(seq 1 "$REPS"); do
  for mode in $MODES; do
    v=$(one "$mode" "$rep")
    R[$mode]="${R[$mode]:-} $v"
    echo "rep $rep $mode: $v exchanges/s"
  done
done
echo
for mode in $MODES; do
  echo "$mode: ${R[$mode]} -> median $(printf '%s\n' ${R[$mode]} | sort -n | awk '{a[NR]=$1} END {print (NR%2)?a[(NR+1)/2]:(a[NR/2]+a[NR/2+1])/2}')"
done
echo "logs in $WORK"
