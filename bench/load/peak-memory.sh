#!/usr/bin/env bash
# Peak memory of one table build against the server's model: for each body, the model's estimate
# (the 422 of a server whose compute memory budget is 1 byte carries it as `estimate`: 1.25 × the
# model) and the measured peak, VmHWM of a fresh glory-server (2 build threads) after one POST
# waited for inline, minus its VmHWM after start.
#
#   SERVER=path/to/glory-server bench/load/peak-memory.sh     # else builds the release binary
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
cd "$ROOT"
if [ -z "${SERVER:-}" ]; then
    cargo build --release --bin glory-server
    SERVER=${CARGO_TARGET_DIR:-$ROOT/target}/release/glory-server
fi
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
port() { python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }
hwm() { awk '/^VmHWM:/ {print $2}' "/proc/$1/status"; }
start() {  # start a server with these extra flags; sets PID and BASE
    local p; p=$(port)
    BASE=http://127.0.0.1:$p
    RUST_LOG=warn "$SERVER" --listen "127.0.0.1:$p" --store "$TMP/store-$p" --compute-threads 2 \
        --small-threads 2 --inline-seconds 100000 --request-timeout-s 100000 "$@" > "$TMP/log-$p" 2>&1 &
    PID=$!
    for _ in $(seq 200); do curl -fsS "$BASE/healthz" >/dev/null 2>&1 && break; sleep 0.1; done
}
stop() { kill "$PID"; wait "$PID" 2>/dev/null || true; }
row() {  # label, body
    start --compute-memory-budget-bytes 1
    local est; est=$(curl -sS -H 'content-type: application/json' -d "$2" "$BASE/v1/luts" \
        | python3 -c 'import json,sys; print(json.load(sys.stdin)["estimate"])')
    stop
    start --compute-memory-budget-bytes 100000000000
    local before after t
    before=$(hwm "$PID")
    t=$(curl -sS -o /dev/null -w '%{http_code} %{time_total}' -H 'content-type: application/json' -d "$2" "$BASE/v1/luts")
    after=$(hwm "$PID")
    stop
    python3 -c "
est, before, after = $est, $before, $after
model = est / 1.25 / 1e6
peak = (after - before) * 1024 / 1e6
print(f'$1 | ${t% *} | {before} | {after} | ${t#* } | {peak:.1f} | {model:.1f} | {model / peak:.2f}')"
}
OUT=$ROOT/bench/results/peak-memory-$(date -u +%Y-%m-%dT%H%M).txt
{
    echo "# bench/load/peak-memory.sh  $(date -u +%Y-%m-%dT%H:%M:%SZ)  $(nproc) CPUs, load average $(cut -d' ' -f1-3 /proc/loadavg)"
    echo "# columns: table | HTTP status | VmHWM before (kB) | VmHWM after (kB) | wall s | peak above start (MB) | model (MB, before the 1.25 margin) | model / peak"
    row "r_eff 10, v_eff 0.05, 400:700:3, 0:180:1801, tol 1e-2" \
        '{"distribution": "gamma:reff_um=10,veff=0.05", "wavelengths_nm": "400:700:3", "angles_deg": "0:180:1801", "tolerance": 1e-2, "precision": "f32"}'
    row "r_eff 15, v_eff 0.05, 400:700:3, 90:180:901, tol 1e-2" \
        '{"distribution": "gamma:reff_um=15,veff=0.05", "wavelengths_nm": "400:700:3", "angles_deg": "90:180:901", "tolerance": 1e-2, "precision": "f32"}'
    row "r_eff 10, v_eff 0.1, 400:700:3, 120:180:1201, tol 1e-3" \
        '{"distribution": "gamma:reff_um=10,veff=0.1", "wavelengths_nm": "400:700:3", "angles_deg": "120:180:1201", "tolerance": 1e-3, "precision": "f32"}'
    row "r_eff 20, v_eff 0.05, 400:700:3, 90:180:901, tol 1e-2" \
        '{"distribution": "gamma:reff_um=20,veff=0.05", "wavelengths_nm": "400:700:3", "angles_deg": "90:180:901", "tolerance": 1e-2, "precision": "f32"}'
    row "r_eff 10, v_eff 0.05, 450,650, 90:180:901, tol 1e-2 (the memory test)" \
        '{"distribution": "gamma:reff_um=10,veff=0.05", "wavelengths_nm": "450,650", "angles_deg": "90:180:901", "tolerance": 1e-2, "precision": "f32"}'
} | tee "$OUT"
echo "wrote $OUT" >&2
