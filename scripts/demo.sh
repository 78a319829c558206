#!/usr/bin/env bash
# The project's main job, on the simulator (make demo runs scripts/setup.sh first):
#  1. start the sim stack (ros2 run mmir_bringup bringup backend:=sim) and the recorder
#     (ros2 run mmir_bag record --robot mmir_v2 --surface carpet);
#  2. drive a scripted run on gait_command: 6 Hz straight, then a left turn, then stop;
#  3. stop the recorder (SIGINT), convert the bag to CSV (bag_to_csv) and summarize it
#     (scripts/summarize_run.py), compare the model with the bag;
#  4. compare, diagnose and report on the bundled measured run with a hidden effect
#     (ros2_ws/src/mmir_sim/data/measured_carpet_mass_split.csv), printing the ladder and
#     where the report is.
# Everything stays on loopback (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST) in a ROS_DOMAIN_ID of
# its own, leased like the tests' (a lock in $TMPDIR/mmir-ros-domains). Environment:
#   MMIR_DEMO_OUT      output folder (default: a new temp dir)
#   MMIR_DEMO_DRIVE_S  length of the scripted run (s, default 10)
#   MMIR_DEMO_CANDIDATES  comma-separated effects diagnose and report try (default: all)
#   MMIR_DEMO_SKIP_SIM=1  skip steps 1-3 (the offline part only)
# The process group IDs of the children go to $MMIR_DEMO_OUT/children.pids.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
# shellcheck source=/dev/null
source "$ROOT/env.sh"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
unset ROS_LOCALHOST_ONLY ROS_STATIC_PEERS
out=${MMIR_DEMO_OUT:-$(mktemp -d "${TMPDIR:-/tmp}/mmir-demo.XXXXXX")}
mkdir -p "$out"
drive_s=${MMIR_DEMO_DRIVE_S:-10}
data="$ROOT/ros2_ws/src/mmir_sim/data/measured_carpet_mass_split.csv"
candidates=()
[ -z "${MMIR_DEMO_CANDIDATES:-}" ] || candidates=(--candidates "$MMIR_DEMO_CANDIDATES")
started=$SECONDS

say() { echo "demo: $*"; }
fail() { echo "demo: $*" >&2; exit 1; }

# ---- child processes: each in its own process group, stopped by SIGINT then SIGKILL
set -m
children=()
stop_group() {  # stop_group PID [seconds]: SIGINT to its group, SIGKILL after the grace time
  local pid=$1 grace=${2:-10} waited=0
  kill -0 "$pid" 2>/dev/null || return 0
  kill -INT -- "-$pid" 2>/dev/null || true
  while kill -0 "$pid" 2>/dev/null && [ "$waited" -lt $((grace * 10)) ]; do
    sleep 0.1; waited=$((waited + 1))
  done
  if kill -0 "$pid" 2>/dev/null; then
    echo "demo: process group $pid did not stop on SIGINT, killing it" >&2
    kill -KILL -- "-$pid" 2>/dev/null || true
  fi
  wait "$pid" 2>/dev/null || true
}
cleanup() {
  local pid
  for pid in "${children[@]}"; do stop_group "$pid" 5; done
  children=()
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

wait_for_line() {  # wait_for_line FILE PATTERN SECONDS PID
  local waited=0
  until grep -q -- "$2" "$1" 2>/dev/null; do
    kill -0 "$4" 2>/dev/null || fail "$(basename "$1" .log) exited early: $(tail -n 3 "$1")"
    [ "$waited" -lt $(($3 * 10)) ] || fail "no '$2' from $(basename "$1" .log) in $3 s (log: $1)"
    sleep 0.1; waited=$((waited + 1))
  done
}

lease_domain() {  # a free ROS_DOMAIN_ID in 1..101, held by a lock on fd 9 while we run
  local dir="${TMPDIR:-/tmp}/mmir-ros-domains" id k
  mkdir -p "$dir"
  for k in $(seq 0 100); do
    id=$(( ($$ + k) % 101 + 1 ))
    exec 9>"$dir/$id.lock"
    if flock -n 9; then export ROS_DOMAIN_ID=$id; return 0; fi
    exec 9>&-
  done
  fail "no free ROS_DOMAIN_ID in 1..101"
}

run_step() {  # run_step NAME CMD...: run, keep the log, one line and exit on failure
  local name=$1; shift
  say "$*"
  if ! "$@" >"$out/$name.log" 2>"$out/$name.err"; then
    cat "$out/$name.log"
    fail "$name failed: $(tail -n 1 "$out/$name.err") (log: $out/$name.err)"
  fi
}

if [ "${MMIR_DEMO_SKIP_SIM:-0}" != 1 ]; then
  lease_domain
  say "ROS_DOMAIN_ID=$ROS_DOMAIN_ID, discovery on localhost only; output in $out"
  bag="$out/sim_run"
  ros2 run mmir_bringup bringup backend:=sim robot:=mmir_v2 surface:=carpet \
    >"$out/bringup.log" 2>&1 &
  children+=($!)
  echo $! >>"$out/children.pids"
  bringup_pid=$!
  wait_for_line "$out/bringup.log" '\[sim_node\]: ready:' 120 "$bringup_pid"
  say "sim stack up: sim_node $(grep '\[sim_node\]: ready:' "$out/bringup.log" | head -n 1 \
    | grep -o 'ready:.*')"
  ros2 run mmir_bag record --robot mmir_v2 --surface carpet -o "$bag" \
    >"$out/record.log" 2>&1 &
  children+=($!)
  echo $! >>"$out/children.pids"
  record_pid=$!
  wait_for_line "$out/record.log" 'recording to' 30 "$record_pid"
  wait_for_line "$out/record.log" 'ground_truth/module_poses' 30 "$record_pid"
  say "recording to $bag; driving for $drive_s s (6 Hz straight, then a 15 deg left turn)"
  # In the background, so that a signal reaches the trap at once (wait returns on it).
  python - "$drive_s" >"$out/drive.log" 2>&1 <<'PY' &
"""Publish a scripted gait on gait_command at 20 Hz, then stop the crank."""
import math
import sys
import time

import rclpy
from mmir_msgs.msg import GaitCommand


def command(crank_hz, theta_deg, enable=True):
    msg = GaitCommand()
    msg.crank_hz, msg.theta_rad, msg.enable = crank_hz, math.radians(theta_deg), enable
    return msg


drive_s = float(sys.argv[1])
rclpy.init()
node = rclpy.create_node('demo_drive')
publisher = node.create_publisher(GaitCommand, 'gait_command', 10)
# Drive only once both the simulator and the recorder subscribe, so that the bag holds
# every command (the recorder subscribes when it discovers this publisher).
deadline = time.monotonic() + 15.0
while publisher.get_subscription_count() < 2 and time.monotonic() < deadline:
    rclpy.spin_once(node, timeout_sec=0.1)
if publisher.get_subscription_count() < 2:
    sys.exit('gait_command has not both the simulator and the recorder subscribed '
             f'({publisher.get_subscription_count()} subscriber(s) after 15 s)')
start = time.monotonic()
while (elapsed := time.monotonic() - start) < drive_s:
    publisher.publish(command(6.0, 0.0 if elapsed < 0.4 * drive_s else 15.0))
    time.sleep(0.05)
for _ in range(10):
    publisher.publish(command(0.0, 0.0, enable=False))
    time.sleep(0.05)
print(f'published {drive_s:g} s of gait commands, then stop')
node.destroy_node()
rclpy.try_shutdown()
PY
  drive_pid=$!
  children+=("$drive_pid")
  wait "$drive_pid" || fail "drive failed: $(tail -n 1 "$out/drive.log")"
  sleep 0.5
  stop_group "$record_pid" 15
  grep -q 'bag complete' "$out/record.log" || fail "the recorder did not close its bag: \
$(tail -n 2 "$out/record.log")"
  stop_group "$bringup_pid" 15
  children=()
  say "recorded $(grep -o 'bag complete:.*' "$out/record.log")"
  run_step bag_to_csv ros2 run mmir_bag bag_to_csv "$bag" "$out/sim_run.csv"
  run_step summarize python "$ROOT/scripts/summarize_run.py" "$out/sim_run.csv"
  cat "$out/summarize.log"
  run_step compare_bag mmir-model compare "$bag" --json "$out/compare_bag.json"
  echo "model vs the simulator's own ground truth (the model with the recorded commands):"
  cat "$out/compare_bag.log"
fi

say "the bundled measured run: $data (hidden: an uneven mass split)"
run_step compare mmir-model compare "$data" --json "$out/compare.json"
cat "$out/compare.log"
run_step diagnose mmir-model diagnose "$data" --json "$out/diagnosis.json" --quiet \
  "${candidates[@]}"
cat "$out/diagnose.log"
run_step report mmir-model report "$data" --out "$out/report" --quiet "${candidates[@]}"
python - "$out/diagnosis.json" <<'PY'
"""Print the error ladder of a diagnosis JSON."""
import json
import sys

diagnosis = json.load(open(sys.argv[1], encoding='utf-8'))
floor = diagnosis['baseline']['noise_floor_m'] * 1000
print(f'error ladder (held-out position RMSE; tracking noise alone gives {floor:.2f} mm):')
for step in diagnosis['ladder']:
    label = ' + '.join(step['effects']) or 'base model'
    print(f"  {label:30s} {step['heldout_rmse_position_m'] * 1000:8.2f} mm")
print(f"selected: {', '.join(diagnosis['selected']) or 'none'}")
PY
say "report: $out/report/index.html"
say "done in $((SECONDS - started)) s; logs and results in $out"
