#!/usr/bin/env bash
# The levels leaderboard across machines that do not keep runs/ (docs/BENCHMARK.md, "Carried
# to another machine or session"): start it in the background from the last pack, stop it and
# commit a new pack.
#
#   bash scripts/leaderboard_session.sh start     # unpack results/levels_leaderboard if runs/ lacks the state, then run
#   bash scripts/leaderboard_session.sh status    # hympc-train leaderboard --status
#   bash scripts/leaderboard_session.sh stop      # stop it, pack it, commit the pack
#
# The leaderboard runs the code of a snapshot of this checkout (a clone in $SNAPSHOT, default
# /tmp/hympc-leaderboard-code, brought to this checkout's HEAD at each start), so that editing
# the checkout while it trains changes no command it starts. Its output goes to
# runs/levels_leaderboard.out. STATE and PACK choose another state file and pack folder.
set -euo pipefail
cd "$(dirname "$0")/.."
STATE=${STATE:-runs/levels_leaderboard.state}
PACK=${PACK:-results/levels_leaderboard}
SNAPSHOT=${SNAPSHOT:-/tmp/hympc-leaderboard-code}

pid_alive() {
  [ -f "$STATE.pid" ] && kill -0 "$(cat "$STATE.pid")" 2>/dev/null
}

case "${1:-}" in
  start)
    if pid_alive; then
      echo "leaderboard already running (pid $(cat "$STATE.pid"))"; exit 1
    fi
    if [ ! -f "$STATE" ] && [ -f "$PACK/PACK.json" ]; then
      python -m hympc_train leaderboard --state "$STATE" --unpack "$PACK"
    fi
    if [ -d "$SNAPSHOT/.git" ]; then
      git -C "$SNAPSHOT" fetch -q "$PWD" HEAD && git -C "$SNAPSHOT" checkout -q --detach FETCH_HEAD
    else
      git clone -q "$PWD" "$SNAPSHOT"
    fi
    mkdir -p "$(dirname "$STATE")"
    PYTHONPATH="$SNAPSHOT" nohup setsid python -P -m hympc_train leaderboard --state "$STATE" \
      > "${STATE%.state}.out" 2>&1 &
    sleep 5
    echo "started at $(git -C "$SNAPSHOT" rev-parse --short HEAD): pid $(cat "$STATE.pid" 2>/dev/null || echo '?'), output ${STATE%.state}.out"
    ;;
  status)
    python -m hympc_train leaderboard --state "$STATE" --status
    ;;
  stop)
    if pid_alive; then
      pid=$(cat "$STATE.pid")
      kill -- "-$pid" 2>/dev/null || kill "$pid"   # its process group (setsid): the jobs too
      for _ in $(seq 60); do kill -0 "$pid" 2>/dev/null || break; sleep 1; done
      echo "stopped pid $pid"
    fi
    python -m hympc_train leaderboard --state "$STATE" --pack "$PACK"
    git add -A "$PACK"
    git commit -q -m "$PACK: the leaderboard's runs at $(date -u +'%Y-%m-%d %H:%M') UTC" -- "$PACK" && git log --oneline -1
    ;;
  *)
    echo "usage: $0 start|status|stop"; exit 2
    ;;
esac
