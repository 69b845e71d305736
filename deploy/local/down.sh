#!/usr/bin/env bash
# down.sh — stop everything deploy/local/up.sh started and remove its temporary state.
#
# Which set: the directory given as $1, else GLORY_DEPLOY_STATE, else the one up.sh started last
# (recorded in ${TMPDIR:-/tmp}/glory-deploy-last.<uid>). nginx and the replicas are sent SIGTERM
# (the replicas then finish in-flight work) and SIGKILL after 10 s; then SeaweedFS, SIGKILL after
# 1 s (its data are removed with the state). Only pids recorded under
# <state>/pid/ whose command line is still the one started are signalled.
set -uo pipefail
log() { echo "down.sh: $*" >&2; }

LAST=${TMPDIR:-/tmp}/glory-deploy-last.$(id -u)
STATE=${1:-${GLORY_DEPLOY_STATE:-}}
if [[ -z $STATE && -f $LAST ]]; then STATE=$(cat "$LAST"); fi
if [[ -z $STATE ]]; then log "nothing to stop (no state directory given or recorded)"; exit 0; fi
if [[ ! -d $STATE ]]; then log "$STATE is gone already"; [[ -f $LAST && $(cat "$LAST") == "$STATE" ]] && rm -f "$LAST"; exit 0; fi
[[ -f $STATE/.glory-deploy ]] || { log "$STATE was not made by up.sh; leaving it alone"; exit 1; }

# The pid in pid/<name> if that process still runs what start-<name>.sh started.
live_pid() {
  local f=$1 pid exe
  pid=$(cat "$f" 2>/dev/null) || return 1
  [[ $pid =~ ^[0-9]+$ ]] || return 1
  [[ -r /proc/$pid/cmdline ]] || return 1
  # The starter names the binary; the process must still be it (a pid can be reused).
  exe=$(tr '\0' ' ' <"/proc/$pid/cmdline")
  case $(basename "$f") in
    weed) [[ $exe == *" server "*"-dir=$STATE/weed"* ]] ;;
    nginx) [[ $exe == *nginx* ]] ;;
    replica-*) [[ $exe == *"--store s3://"* ]] ;;
    *) false ;;
  esac || return 1
  echo "$pid"
}

# Sends SIGTERM to the live processes of the given pid files, waits up to $1 tenths of a second
# for them to leave, then SIGKILLs the rest (saying so when $2 is "say"); counts them in `stopped`.
stopped=0
stop() {
  local tenths=$1 say=$2 f pid p
  shift 2
  local pids=() alive=()
  for f in "$@"; do
    [[ -e $f ]] || continue
    if pid=$(live_pid "$f"); then
      kill -TERM "$pid" 2>/dev/null && pids+=("$pid")
    fi
  done
  stopped=$((stopped + ${#pids[@]}))
  for _ in $(seq 1 "$tenths"); do
    alive=()
    for p in "${pids[@]}"; do kill -0 "$p" 2>/dev/null && alive+=("$p"); done
    ((${#alive[@]} == 0)) && return 0
    sleep 0.1
  done
  for p in "${alive[@]}"; do
    [[ $say == say ]] && log "pid $p did not stop in $((tenths / 10)) s; SIGKILL"
    kill -KILL "$p" 2>/dev/null
  done
}
# nginx first (no new requests), with the replicas (they drain, storing what they computed), and
# only then the store they store into. The store's data go with the state directory, so it gets
# a second, not the replicas' ten.
stop 100 say "$STATE"/pid/nginx "$STATE"/pid/replica-*
stop 10 quiet "$STATE"/pid/weed
# nginx workers leave with their master; give them a moment.
sleep 0.2
rm -rf "$STATE"
[[ -f $LAST && $(cat "$LAST") == "$STATE" ]] && rm -f "$LAST"
log "stopped $stopped processes and removed $STATE"
exit 0
