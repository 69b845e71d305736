#!/usr/bin/env bash
# The service under hostile load, in three configurations of one glory-server each:
#   token     a bearer token (anonymous pictures may start only small computations);
#   budget    no token, clients keyed by X-Forwarded-For: the per-client budget alone stands
#             between an anonymous flood and the pool (the flood's client may start what its
#             budget holds, then 429);
#   public    no token, --public: nothing is computed; cached pictures and approximate previews.
# Each is measured idle, then after 19 anonymous GETs of pictures whose tables are not cached (the
# load that once filled the pool): 200 cached GETs (a table and a picture, glory-load at 100/s for
# 2 s, latency from the intended send time) and five POSTs of small new tables (with the token; from
# another client than the flood's; from the flood's client, over its budget; refused in public
# mode). The ratio of each p99 to the same server's idle one, measured in the same run, is the result.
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
SPID=
trap '[ -n "$SPID" ] && kill $SPID 2>/dev/null; wait 2>/dev/null || true; rm -rf "$TMP"' EXIT
TOKEN=hostile-bench-token
FLOOD='x-forwarded-for: 198.51.100.1'
OTHER='x-forwarded-for: 198.51.100.2'
BODY='{"distribution": "gamma:reff_um=4,veff=0.05", "wavelengths_nm": "400:700:7",
       "angles_deg": "170:180:101", "tolerance": 1e-2, "precision": "f32"}'
PICTURE='/v1/render.png?width=320&height=240&wavelengths_nm=400:700:7&distribution=gamma:reff_um%3D4,veff%3D0.05'
# The flood's pictures: 32 × 24, 120°, r_eff 40 µm, one v_eff each (the load of the report; their
# tables are estimated over the default memory budget), or with FLOOD_REFF/FLOOD_FOV others.
flood_url() { echo "/v1/render.png?width=32&height=24&fov_deg=${FLOOD_FOV:-120}&distribution=gamma%3Areff_um%3D${FLOOD_REFF:-40}%2Cveff%3D0.$((200+$1*5))"; }

start() {  # start a server on store $1 with the other arguments; sets SPID and BASE
    local store=$1; shift
    local port; port=$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
    BASE=http://127.0.0.1:$port
    RUST_LOG=warn "$SERVER" --listen "127.0.0.1:$port" --store "$store" --trust-forwarded-for "$@" \
        >> "$TMP/server.log" 2>&1 &
    SPID=$!
    for _ in $(seq 100); do curl -fsS "$BASE/healthz" >/dev/null 2>&1 && break; sleep 0.1; done
}
stop() { kill "$SPID"; wait "$SPID" 2>/dev/null || true; SPID=; }
warm() {  # the cached table and picture; prints the table's id
    curl -sS -D - -o /dev/null "$@" -H 'content-type: application/json' -d "$BODY" "$BASE/v1/luts" \
        | grep -i '^location:' | sed 's#.*/v1/luts/##' | tr -d '\r\n'
    curl -sS -o /dev/null "$@" "$BASE$PICTURE"
}
posts() {  # five POSTs of new small tables with these headers: statuses, and the slowest one's seconds
    local tag=$1; shift
    local worst=0 t codes=""
    for i in 1 2 3 4 5; do
        t=$(curl -sS -o /dev/null -w '%{http_code} %{time_total}' "$@" -H 'content-type: application/json' \
            -d "{\"distribution\": \"gamma:reff_um=4,veff=0.05\", \"wavelengths_nm\": \"550\",
                 \"angles_deg\": \"170:180:11\", \"temperature_c\": $tag$i, \"precision\": \"f32\"}" "$BASE/v1/luts")
        codes="$codes ${t% *}"
        worst=$(python3 -c "print(max($worst, ${t#* }))")
    done
    echo "statuses$codes slowest_s=$worst"
}
phase() {  # name, then posts' arguments
    local name=$1; shift
    echo "## $name"
    echo "table   $("$LOAD" --url "$BASE/v1/luts/$ID" --rate 100 --duration 2 --connections 4 --warmup 0)"
    echo "picture $("$LOAD" --url "$BASE$PICTURE" --rate 100 --duration 2 --connections 4 --warmup 0)"
    echo "posts   $(posts "$@")"
}
flood() {  # 19 anonymous GETs of uncached pictures from the flood's client, then what they started
    echo "## 19 anonymous GETs of uncached pictures (status counts)"
    for i in $(seq 0 18); do
        curl -sS -o /dev/null -w '%{http_code}\n' -H "$FLOOD" "$BASE$(flood_url "$i")"
    done | sort | uniq -c
    sleep 1
    curl -sS "$BASE/metrics" | grep -E '^glory_(compute_queue_depth|compute_running|refusals_total)' || true
}
OUT=$ROOT/bench/results/hostile-$(date -u +%Y-%m-%dT%H%M).txt
{
    echo "# bench/load/hostile.sh  $(date -u +%Y-%m-%dT%H:%M:%SZ)  $(nproc) CPUs, load average $(cut -d' ' -f1-3 /proc/loadavg)"
    AUTH="authorization: Bearer $TOKEN"

    echo "# scenario token: GLORY_AUTH_TOKEN set, --anonymous preview (the default)"
    GLORY_AUTH_TOKEN=$TOKEN start "$TMP/token"
    ID=$(warm -H "$AUTH")
    phase idle 1 -H "$AUTH"
    flood
    phase "after the anonymous GETs" 2 -H "$AUTH"
    stop

    echo "# scenario budget: no token, --client-budget-seconds 30 per client (by X-Forwarded-For);"
    echo "# the flood's pictures r_eff 20 µm at 40° (tables of about 12 s each, within the memory budget)"
    start "$TMP/budget" --client-budget-seconds 30
    ID=$(warm -H "$OTHER")
    phase idle 3 -H "$OTHER"
    FLOOD_REFF=20 FLOOD_FOV=40 flood
    phase "after the anonymous GETs (POSTs from another client, while the flood's tables compute)" 4 -H "$OTHER"
    echo "the flood's client, five more uncached pictures (status, seconds):"
    for i in 19 20 21 22 23; do
        curl -sS -o /dev/null -w '  %{http_code} %{time_total}\n' -H "$FLOOD" "$BASE$(FLOOD_REFF=20 FLOOD_FOV=40 flood_url "$i")"
    done
    curl -sS "$BASE/metrics" | grep -E '^glory_(compute_queue_depth|compute_running|refusals_total)' || true
    stop

    echo "# scenario public: no token, --public, on a store that holds the table (computed before)"
    start "$TMP/public"
    ID=$(warm -H "$OTHER")
    stop
    start "$TMP/public" --public
    curl -sS -o /dev/null "$BASE$PICTURE"   # the cached table's picture, rendered once
    phase idle 6 -H "$OTHER"
    flood
    echo "## 19 anonymous GETs of the same pictures' previews (status counts, wall seconds)"
    for i in $(seq 0 18); do
        curl -sS -o /dev/null -w '%{http_code} %{time_total}\n' -H "$FLOOD" "$BASE${PREVIEW:-/v1/preview.png}?$(flood_url "$i" | cut -d'?' -f2)"
    done | awk '{n[$1]++; if ($2 > m) m = $2} END {for (c in n) print "  " n[c], c; print "  slowest_s=" m}'
    phase "after the anonymous GETs" 7 -H "$OTHER"
    stop
} 2>&1 | tee "$OUT"
python3 - "$OUT" <<'PY'
import re, sys
text = open(sys.argv[1]).read()
for block in re.split(r"^# scenario ", text, flags=re.M)[1:]:
    name = block.split(":")[0]
    p = lambda kind: [float(x) for x in re.findall(rf"^{kind}\s.*p99_ms=([0-9.]+)", block, re.M)]
    s = [float(x) for x in re.findall(r"^posts .*slowest_s=([0-9.]+)", block, re.M)]
    t, pic = p("table"), p("picture")
    print(f"{name}: table p99 {t[0]:.1f} -> {t[1]:.1f} ms ({t[1]/t[0]:.2f}x), picture p99 {pic[0]:.1f} -> "
          f"{pic[1]:.1f} ms ({pic[1]/pic[0]:.2f}x), slowest POST {s[0]*1e3:.0f} -> {s[1]*1e3:.0f} ms ({s[1]/s[0]:.2f}x)")
PY
echo "wrote $OUT"
