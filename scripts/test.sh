#!/usr/bin/env bash
# The whole test suite: pytest over ros2_ws/src/*/test and tests/ (pyproject.toml: testpaths),
# in the set-up environment, with discovery limited to this machine. Run after scripts/setup.sh.
# Extra arguments go to pytest (e.g. scripts/test.sh -k roundtrip -x).
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$ROOT"
# shellcheck source=/dev/null
source "$ROOT/env.sh"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
rc=0
python -m pytest "$@" || rc=$?
case $rc in
  0) ;;
  5) echo "test: pytest collected no tests: treated as a failure" >&2; exit 1 ;;
  *) echo "test: pytest failed (exit code $rc)" >&2; exit "$rc" ;;
esac
