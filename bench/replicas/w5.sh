#!/usr/bin/env bash
# w5.sh — the W5 glory table (gamma r_eff 10 µm, v_eff 0.1, 380–780 nm × 41, 601 angles
# 150–180°, tolerance 1e-3) on deploy/local's set, split into wavelength chunks: one replica
# against three, each replica with one worker and one builder thread (RAYON_NUM_THREADS=1), in
# one run; and the same table unchunked on one replica, for the chunks' overhead. Reports wall
# seconds from the POST to `done` and the replicas' CPU seconds (user + sys, /proc/<pid>/stat).
#
#   GLORY_SERVER_BIN=target/release/glory-server bench/replicas/w5.sh [OUT]
set -euo pipefail
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
ROOT=$(cd "$HERE/../.." && pwd)
OUT=${1:-$ROOT/bench/results/replicas-w5-$(date -u +%Y-%m-%dT%H%M).txt}
BODY='{"distribution":"gamma:reff_um=10,veff=0.1","wavelengths_nm":"380:780:41","angles_deg":"150:180:601","index":"water","temperature_c":10,"tolerance":1e-3,"precision":"f32"}'
TICK=$(getconf CLK_TCK)

cpu_of() { # state dir → CPU seconds of its replicas
  local total=0 f pid t
  for f in "$1"/pid/replica-*; do
    pid=$(cat "$f")
    # utime and stime are fields 14 and 15 of /proc/<pid>/stat (after the command's parentheses).
    t=$(sed 's/^.*) //' "/proc/$pid/stat" | awk '{print $12 + $13}')
    total=$((total + t))
  done
  echo "scale=2; $total / $TICK" | bc
}

run() { # label, replicas, chunk_s
  local label=$1 n=$2 chunk=$3 state url t0 t1 job
  state=$(mktemp -d "${TMPDIR:-/tmp}/glory-w5.XXXXXX")
  rmdir "$state"
  url=$(GLORY_DEPLOY_STATE=$state GLORY_REPLICAS=$n GLORY_WORKERS=1 RAYON_NUM_THREADS=1 \
    GLORY_INLINE_SECONDS=0 GLORY_CHUNK_S=$chunk GLORY_CHUNK_WAVELENGTHS=4 \
    GLORY_JOB_GRACE_S=600 "$ROOT/deploy/local/up.sh" 2>/dev/null | tail -n 1)
  local cpu0
  cpu0=$(cpu_of "$state")
  t0=$(date +%s.%N)
  job=$(curl -sS -X POST -H 'content-type: application/json' --data "$BODY" "$url/v1/luts" \
    | python3 -c 'import json,sys; print(json.load(sys.stdin)["job"])')
  while :; do
    s=$(curl -sS "$url$job" | python3 -c 'import json,sys; print(json.load(sys.stdin)["state"])')
    [[ $s == done ]] && break
    [[ $s == failed || $s == cancelled ]] && { echo "job $s" >&2; exit 1; }
    sleep 0.2
  done
  t1=$(date +%s.%N)
  local cpu1 per
  cpu1=$(cpu_of "$state")
  per=""
  for u in $(grep ^REPLICA_URLS= "$state/env" | cut -d= -f2 | tr , ' '); do
    per+=" $(curl -sS "$u/metrics" | awk '/^glory_tables_computed_total /{print $2}')"
  done
  printf '%-28s replicas %d  wall %6.2f s  cpu %7.2f s  tables computed per replica:%s\n' \
    "$label" "$n" "$(echo "$t1 - $t0" | bc)" "$(echo "$cpu1 - $cpu0" | bc)" "$per"
  "$ROOT/deploy/local/down.sh" "$state" >/dev/null 2>&1
}

{
  echo "# W5 on deploy/local (SeaweedFS + nginx), one worker and one builder thread per replica"
  echo "# $(date -u +%Y-%m-%dT%H:%M:%SZ)  $(nproc) CPUs  $(uname -r)  load: $(cut -d' ' -f1-3 /proc/loadavg)"
  echo "# machine shared with other builds: compare rows of this run only"
  run "unchunked, one replica" 1 1e9
  run "chunked (11 chunks), one" 1 0.2
  run "chunked (11 chunks), three" 3 0.2
  echo "# load at the end: $(cut -d' ' -f1-3 /proc/loadavg)"
} | tee "$OUT"
