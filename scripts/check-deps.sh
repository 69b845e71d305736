#!/usr/bin/env bash
# The crate map of ARCHITECTURE.md, checked against what Cargo resolves:
#   - the server depends on the request layer, the renderer and the format, never on the client;
#   - the table client builds without plotting, command-line or image crates;
#   - the request layer and the format know nothing of the renderer, the client or HTTP;
#   - the exports read tables (format, optics) and link no request layer, renderer, client or server.
#   - the Python module links neither the CLI nor the server, nor plotting or PNG crates (exr it
#     links through the exports' texture writer).
# Exits non-zero naming the first dependency that breaks the map.
set -euo pipefail
cd "$(dirname "$0")/.."

fail=0
deps() { cargo tree --locked -e normal -p "$1" --prefix none --format '{p}' | awk '{print $1}' | sort -u; }
forbid() {
  local crate=$1; shift
  local have
  have=$(deps "$crate")
  for bad in "$@"; do
    if grep -qx "$bad" <<<"$have"; then
      echo "dependency map broken: $crate depends on $bad"
      fail=1
    fi
  done
}
forbid glory-server glory-client glory-cli plotters indicatif ureq
forbid glory-client plotters clap exr png indicatif glory-render glory-server axum tokio
forbid glory-request glory-render glory-client glory-server ureq axum tokio png exr plotters clap
forbid glory-format glory-optics glory-request glory-render glory-client
forbid glory-optics glory-format glory-request glory-render glory-client
forbid glory-render glory-client glory-server ureq axum tokio plotters clap
forbid glory-export glory-request glory-render glory-client glory-server glory-cli ureq axum tokio png plotters clap
forbid glory-python glory-cli glory-server axum tokio plotters clap indicatif png
n_client=$(deps glory-client | wc -l)
n_cli=$(deps glory-cli | wc -l)
n_server=$(deps glory-server | wc -l)
echo "dependency map holds: glory-client $n_client packages, glory-cli $n_cli, glory-server $n_server"
exit $fail
