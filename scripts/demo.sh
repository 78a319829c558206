#!/usr/bin/env bash
# The project's main job on the simulator, for now: a 5 s mmir-model run of mmir_v2 on carpet at
# 6 Hz, straight, written as an mmir-trajectory-v1 CSV, then a summary computed from that CSV.
# Run after scripts/setup.sh (make demo does both). Output folder: $MMIR_DEMO_OUT or a temp dir.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
# shellcheck source=/dev/null
source "$ROOT/env.sh"
out=${MMIR_DEMO_OUT:-$(mktemp -d "${TMPDIR:-/tmp}/mmir-demo.XXXXXX")}
mkdir -p "$out"
csv="$out/run.csv"
if [ ! -x "$ROOT/ros2_ws/install/mmir_sim/lib/mmir_sim/mmir-model" ]; then
  echo "demo: mmir-model is not available yet (mmir_sim has no 'mmir-model' entry point; issue 3)" >&2
  exit 1
fi
cmd=(mmir-model simulate --robot mmir_v2 --surface carpet --crank-hz 6 --theta-deg 0
     --duration 5 --out "$csv")
echo "demo: ${cmd[*]}"
"${cmd[@]}" >"$out/mmir-model.log" 2>&1 || {
  echo "demo: mmir-model failed: $(tail -n 1 "$out/mmir-model.log") (log: $out/mmir-model.log)" >&2
  exit 1
}
python "$ROOT/scripts/summarize_run.py" "$csv"
