#!/usr/bin/env bash
# Runs schemathesis against a running glory-server and fails on any server error or any response
# that breaks openapi.yaml. The test `schemathesis.rs` starts a test server (the real router with
# a made-up table source) and passes its URL.
#
# usage: server/tests/it/schemathesis.sh BASE_URL
#   GLORY_PYTHON: the Python whose environment has schemathesis (default: python3).
#   GLORY_SCHEMATHESIS_MAX_EXAMPLES (default 30), GLORY_SCHEMATHESIS_MAX_TIME seconds (default 120).
set -euo pipefail

BASE=${1:?usage: schemathesis.sh BASE_URL}
PY=${GLORY_PYTHON:-python3}
MAX_EXAMPLES=${GLORY_SCHEMATHESIS_MAX_EXAMPLES:-30}
MAX_TIME=${GLORY_SCHEMATHESIS_MAX_TIME:-120}

REPORT=$(mktemp -d)
trap 'rm -rf "$REPORT"' EXIT

set +e
# From the temporary directory, so that schemathesis's cache (.schemathesis/) stays out of the tree.
cd "$REPORT"
"$PY" -m schemathesis.cli run "$BASE/openapi.yaml" \
    --checks not_a_server_error,status_code_conformance,content_type_conformance,response_schema_conformance \
    --max-examples "$MAX_EXAMPLES" --max-time "$MAX_TIME" --seed 1 --workers 1 \
    --request-timeout 20 --no-color
rc=$?
set -e
exit "$rc"
