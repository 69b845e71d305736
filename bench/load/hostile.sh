#!/usr/bin/env bash
# The service under hostile load: one glory-server with a bearer token, first idle, then after
# 19 anonymous GETs of pictures whose tables are not cached (the load that once filled the pool).
# Each phase measures 200 cached GETs (a table and a picture, glory-load at 100/s for 2 s) and a few
# authorised POSTs of small new tables; the ratio of their p99 to the idle server's is the result.
#
#   SERVER=path/to/glory-server bench/load/hostile.sh     # else builds the release binary
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
cd "$ROOT"
TARGET=${CARGO_TARGET_DIR:-}
if [ -z "${SERVER:-}" ]; then
    cargo build --release --bin glory-server
    SERVER=${TARGET:-$ROOT/target}/release/glory-server
fi
cargo build --release --manifest-path bench/load/Cargo.toml
LOAD=${TARGET:-$ROOT/bench/load/target}/release/glory-load
TMP=$(mktemp -d)
PORT=$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
BASE=http://127.0.0.1:$PORT
TOKEN=hostile-bench-token
GLORY_AUTH_TOKEN=$TOKEN RUST_LOG=warn "$SERVER" --listen "127.0.0.1:$PORT" --store "$TMP/store" \
    > "$TMP/server.log" 2>&1 &
SPID=$!
trap 'kill $SPID 2>/dev/null || true; wait 2>/dev/null || true; rm -rf "$TMP"' EXIT
for _ in $(seq 100); do curl -fsS "$BASE/healthz" >/dev/null 2>&1 && break; sleep 0.1; done
AUTH="authorization: Bearer $TOKEN"
BODY='{"distribution": "gamma:reff_um=4,veff=0.05", "wavelengths_nm": "400:700:7",
       "angles_deg": "170:180:101", "tolerance": 1e-2, "precision": "f32"}'
ID=$(curl -sS -D - -o /dev/null -H "$AUTH" -H 'content-type: application/json' -d "$BODY" "$BASE/v1/luts" \
    | grep -i '^location:' | sed 's#.*/v1/luts/##' | tr -d '\r\n')
PICTURE='/v1/render.png?width=320&height=240&wavelengths_nm=400:700:7&distribution=gamma:reff_um%3D4,veff%3D0.05'
curl -sS -o /dev/null -H "$AUTH" "$BASE$PICTURE"
posts() {  # five authorised POSTs of new small tables: the slowest one's seconds
    local worst=0 t
    for i in 1 2 3 4 5; do
        t=$(curl -sS -o /dev/null -w '%{http_code} %{time_total}' -H "$AUTH" -H 'content-type: application/json' \
            -d "{\"distribution\": \"gamma:reff_um=4,veff=0.05\", \"wavelengths_nm\": \"550\",
                 \"angles_deg\": \"170:180:11\", \"temperature_c\": $1$i, \"precision\": \"f32\"}" "$BASE/v1/luts")
        echo "    post $i: $t" >&2
        worst=$(python3 -c "print(max($worst, ${t#* }))")
    done
    echo "$worst"
}
phase() {
    echo "## $1"
    echo "table   $("$LOAD" --url "$BASE/v1/luts/$ID" --rate 100 --duration 2 --connections 4 --warmup 0)"
    echo "picture $("$LOAD" --url "$BASE$PICTURE" --rate 100 --duration 2 --connections 4 --warmup 0)"
    echo "posts   slowest of 5: $(posts "$2") s"
}
OUT=$ROOT/bench/results/hostile-$(date -u +%Y-%m-%dT%H%M).txt
{
    echo "# bench/load/hostile.sh  $(date -u +%Y-%m-%dT%H:%M:%SZ)  $(nproc) CPUs, load average $(cut -d' ' -f1-3 /proc/loadavg)"
    phase idle 1
    echo "## 19 anonymous GETs of uncached pictures (status counts)"
    for i in $(seq 0 18); do
        curl -sS -o /dev/null -w '%{http_code}\n' \
            "$BASE/v1/render.png?width=32&height=24&fov_deg=120&distribution=gamma%3Areff_um%3D40%2Cveff%3D0.$((200+i*5))"
    done | sort | uniq -c
    curl -sS "$BASE/metrics" | grep -E '^glory_(compute_queue_depth|compute_running|refusals_total)' || true
    phase "after the anonymous GETs" 2
} 2>&1 | tee "$OUT"
echo "wrote $OUT"
