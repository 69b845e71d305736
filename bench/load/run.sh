#!/usr/bin/env bash
# Load benchmark of glory-server's cached GETs, with nginx serving the same bytes as static files
# in the same run as the peer.
#
#   bench/load/run.sh            # RATE=2000 DURATION=10 CONNECTIONS=16 ROUNDS=5
#                                # SERVER_CPUS=0 CLIENT_CPUS=1 WRK_DURATION=5
#
# Starts a release glory-server (real table source) on a temporary store, POSTs a small table and
# renders one picture (so both are cached), copies their bytes into an nginx root, then for each
# of the four targets (glory /v1/luts/{id}, nginx lut, glory /v1/render.png, nginx png) runs
#   1. glory-load (bench/load/src/main.rs): a fixed RATE, latency from the intended send time;
#   2. wrk --latency: closed loop, as fast as it goes (throughput; its latencies are not at a fixed
#      rate), ROUNDS times, glory and nginx alternately (glory lut, nginx lut, glory png, nginx png,
#      then again), so that both see the same machine; the ratio of each round, and their median.
# The machine is shared: glory-server and nginx run pinned to the same CPUs (SERVER_CPUS, with as
# many nginx workers as glory's runtime has threads: one per CPU of the set), the load
# generators to others (CLIENT_CPUS), so that neither side takes the other's CPU. RATE=0 skips
# the fixed-rate part.
# Writes everything to bench/results/load-<UTC time>.txt and prints it.
set -euo pipefail

ROOT=$(cd "$(dirname "$0")/../.." && pwd)
RATE=${RATE:-2000}
DURATION=${DURATION:-10}
CONNECTIONS=${CONNECTIONS:-16}
ROUNDS=${ROUNDS:-5}
WRK_DURATION=${WRK_DURATION:-5}
SERVER_CPUS=${SERVER_CPUS:-0}
CLIENT_CPUS=${CLIENT_CPUS:-1}
# CPUs in a taskset list such as 0 or 0-1 or 0,2.
ncpus() {
    python3 -c 'import sys
n = 0
for part in sys.argv[1].split(","):
    a, _, b = part.partition("-")
    n += int(b) - int(a) + 1 if b else 1
print(n)' "$1"
}
SERVER_THREADS=$(ncpus "$SERVER_CPUS")
NGINX=${NGINX:-/usr/sbin/nginx}
WRK=${WRK:-wrk}

cd "$ROOT"
TARGET=${CARGO_TARGET_DIR:-}
# SERVER=path/to/glory-server skips its release build (e.g. a binary built already).
if [ -z "${SERVER:-}" ]; then
    cargo build --release --bin glory-server
    SERVER=${TARGET:-$ROOT/target}/release/glory-server
fi
cargo build --release --manifest-path bench/load/Cargo.toml
LOAD=${TARGET:-$ROOT/bench/load/target}/release/glory-load

TMP=$(mktemp -d)
chmod 755 "$TMP"
mkdir -p "$TMP/store" "$TMP/www/luts" "$TMP/logs"
free_port() { python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }
PORT=$(free_port)
NPORT=$(free_port)
BASE=http://127.0.0.1:$PORT
NBASE=http://127.0.0.1:$NPORT

# Per-request log lines are INFO; at 2000 req/s they would measure the log writer, not the service.
RUST_LOG=${RUST_LOG:-warn} taskset -c "$SERVER_CPUS" "$SERVER" --listen "127.0.0.1:$PORT" --store "$TMP/store" \
    > "$TMP/logs/server.log" 2>&1 &
SPID=$!
NPID=
cleanup() {
    kill "$SPID" 2>/dev/null || true
    [ -n "$NPID" ] && kill "$NPID" 2>/dev/null || true
    wait 2>/dev/null || true
    rm -rf "$TMP"
}
trap cleanup EXIT
for _ in $(seq 100); do curl -fsS "$BASE/healthz" >/dev/null 2>&1 && break; sleep 0.1; done

# A small real table (seconds to build), then a picture of 320 × 240 with 7 wavelengths.
BODY='{"distribution": "gamma:reff_um=4,veff=0.05", "wavelengths_nm": "400:700:7",
       "angles_deg": "170:180:101", "index": "water", "tolerance": 1e-2, "precision": "f32"}'
for _ in $(seq 600); do
    code=$(curl -sS -o "$TMP/www/lut.glorylut" -D "$TMP/headers" -w '%{http_code}' \
        -H 'content-type: application/json' -d "$BODY" "$BASE/v1/luts")
    [ "$code" = 200 ] && break
    sleep 1
done
[ "$code" = 200 ] || { echo "the table was not computed ($code)"; exit 1; }
ID=$(grep -i '^location:' "$TMP/headers" | sed 's#.*/v1/luts/##' | tr -d '\r\n')
cp "$TMP/www/lut.glorylut" "$TMP/www/luts/$ID"
PICTURE='/v1/render.png?width=320&height=240&wavelengths_nm=400:700:7&distribution=gamma:reff_um%3D4,veff%3D0.05'
for _ in $(seq 600); do
    code=$(curl -sS -o "$TMP/www/render.png" -w '%{http_code}' "$BASE$PICTURE")
    [ "$code" = 200 ] && break
    sleep 1
done
[ "$code" = 200 ] || { echo "the picture was not rendered ($code)"; exit 1; }

USER_LINE=
[ "$(id -u)" = 0 ] && USER_LINE="user root;"
cat > "$TMP/nginx.conf" <<EOF
$USER_LINE
worker_processes $SERVER_THREADS;
daemon off;
pid $TMP/nginx.pid;
error_log $TMP/logs/nginx-error.log warn;
events { worker_connections 1024; }
http {
    access_log off;
    sendfile on;
    tcp_nodelay on;
    keepalive_requests 1000000;
    types { image/png png; }
    default_type application/vnd.glory.lut;
    server {
        listen 127.0.0.1:$NPORT;
        root $TMP/www;
        location / { add_header Cache-Control "public, max-age=31536000, immutable"; }
    }
}
EOF
taskset -c "$SERVER_CPUS" "$NGINX" -c "$TMP/nginx.conf" -p "$TMP" &
NPID=$!
for _ in $(seq 100); do curl -fsS -o /dev/null "$NBASE/render.png" 2>/dev/null && break; sleep 0.1; done

OUT=$ROOT/bench/results/load-$(date -u +%Y-%m-%dT%H%M).txt
LOAD_PIN=(taskset -c "$CLIENT_CPUS")
TICK=$(getconf CLK_TCK)
# CPU time (user + sys, clock ticks) of the processes given: fields 14 and 15 of /proc/<pid>/stat.
cpu_ticks() {
    local total=0 pid
    for pid in "$@"; do
        total=$((total + $(sed 's/^.*) //' "/proc/$pid/stat" | awk '{print $12 + $13}')))
    done
    echo "$total"
}
{
    echo "# bench/load/run.sh  $(date -u +%Y-%m-%dT%H:%M:%SZ)  $(nproc) CPUs  $(uname -r)"
    echo "# load average at start: $(cut -d' ' -f1-3 /proc/loadavg)"
    echo "# server and nginx on CPUs $SERVER_CPUS ($SERVER_THREADS runtime threads, $SERVER_THREADS nginx workers); load generators on CPUs $CLIENT_CPUS"
    echo "# table $ID: $(stat -c %s "$TMP/www/lut.glorylut") bytes; picture: $(stat -c %s "$TMP/www/render.png") bytes"
    if [ "$RATE" != 0 ]; then
        echo "# glory-load: rate $RATE/s, $DURATION s (+1 s warm-up), $CONNECTIONS connections"
        for target in "glory-lut $BASE/v1/luts/$ID" "nginx-lut $NBASE/luts/$ID" \
                      "glory-png $BASE$PICTURE" "nginx-png $NBASE/render.png"; do
            set -- $target
            echo "$1 $("${LOAD_PIN[@]}" "$LOAD" --url "$2" --rate "$RATE" --duration "$DURATION" --connections "$CONNECTIONS")"
        done
    fi
    WRK_THREADS=$(ncpus "$CLIENT_CPUS")
    echo "# wrk --latency -t$WRK_THREADS -c$CONNECTIONS -d${WRK_DURATION}s (closed loop, as fast as it goes), $ROUNDS rounds"
    for round in $(seq "$ROUNDS"); do
        for target in "glory-lut $BASE/v1/luts/$ID" "nginx-lut $NBASE/luts/$ID" \
                      "glory-png $BASE$PICTURE" "nginx-png $NBASE/render.png"; do
            set -- $target
            echo "## round $round $1"
            case $1 in glory-*) pids=$SPID ;; *) pids="$NPID $(ps -o pid= --ppid "$NPID")" ;; esac
            t0=$(cpu_ticks $pids)
            "${LOAD_PIN[@]}" "$WRK" --latency -t"$WRK_THREADS" -c"$CONNECTIONS" -d"${WRK_DURATION}s" "$2" \
                | sed -n '/Thread Stats/,$p'
            echo "server_cpu_s: $(echo "scale=3; ($(cpu_ticks $pids) - $t0) / $TICK" | bc)"
        done
    done
    echo "# server metrics after the run"
    curl -sS "$BASE/metrics" | grep -E '^glory_(render_requests|cache_hits|tables_computed)_total' || true
    echo "# load average at the end: $(cut -d' ' -f1-3 /proc/loadavg)"
} | tee "$OUT"
# The rate of each round, each round's ratio to nginx, and the medians.
python3 - "$OUT" <<'PY' | tee -a "$OUT"
import re, statistics, sys
rates, per_cpu = {}, {}
name = None
for line in open(sys.argv[1]):
    m = re.match(r"## round (\d+) (\S+)", line)
    if m:
        name = (int(m.group(1)), m.group(2))
    m = re.match(r"\s*(\d+) requests in ([\d.]+)s", line)
    if m and name:
        count = int(m.group(1))
    m = re.match(r"Requests/sec:\s+([\d.]+)", line)
    if m and name:
        rates[name] = float(m.group(1))
    m = re.match(r"server_cpu_s: ([\d.]+)", line)
    if m and name and float(m.group(1)) > 0:
        per_cpu[name] = count / float(m.group(1))
print("# closed loop by round: requests/s (glory, nginx, ratio), then requests per CPU second of")
print("# the server (glory, nginx, ratio), for the table (lut) and the picture (png)")
ratios = {k: [] for k in ("lut", "png", "lut per CPU s", "png per CPU s")}
for r in sorted({k[0] for k in rates}):
    row = []
    for t in ("lut", "png"):
        g, n = rates.get((r, "glory-" + t)), rates.get((r, "nginx-" + t))
        gc, nc = per_cpu.get((r, "glory-" + t)), per_cpu.get((r, "nginx-" + t))
        if g and n:
            ratios[t].append(g / n)
            row.append(f"{t} {g:7.0f} {n:7.0f} {g / n:.3f}")
        if gc and nc:
            ratios[t + " per CPU s"].append(gc / nc)
            row.append(f"{gc:7.0f} {nc:7.0f} {gc / nc:.3f}")
    print(f"round {r}: " + " | ".join(row))
for t, v in ratios.items():
    if v:
        print(f"median ratio {t}: {statistics.median(v):.3f} (min {min(v):.3f}, max {max(v):.3f}, {len(v)} rounds)")
PY
echo "wrote $OUT"
