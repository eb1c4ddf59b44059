#!/usr/bin/env bash
# Property-based API testing with schemathesis (PyPI) against /openapi.json of a running
# server on a fresh temporary database: no 5xx, every answer's status, content type and
# body as its schema says. Results go to docs/RELIABILITY.md.
#
# Usage: scripts/schemathesis.sh [--max-examples N] [--max-time S] [--workers W] [extra schemathesis args]
# HORSEBACK_BIN=path uses that binary instead of building the release one.
# Auth: a token in HORSEBACK_TOKEN is sent as `Authorization: Bearer …`; without one, the
# server is started with --no-auth when it has that flag.
# Needs: python3 with venv; schemathesis is installed into target/venv-schemathesis/ (or set
# SCHEMATHESIS=/path/to/schemathesis).
set -euo pipefail
cd "$(dirname "$0")/.."

MAX_EXAMPLES=30
MAX_TIME=""
WORKERS=2
EXTRA_ST=()
while [ $# -gt 0 ]; do
  case "$1" in
    --max-examples) MAX_EXAMPLES=$2; shift 2 ;;
    --max-time) MAX_TIME=$2; shift 2 ;;
    --workers) WORKERS=$2; shift 2 ;;
    *) EXTRA_ST+=("$1"); shift ;;
  esac
done

ST=${SCHEMATHESIS:-}
if [ -z "$ST" ]; then
  if [ ! -x target/venv-schemathesis/bin/schemathesis ]; then
    python3 -m venv target/venv-schemathesis
    target/venv-schemathesis/bin/pip install -q schemathesis
  fi
  ST=target/venv-schemathesis/bin/schemathesis
fi
"$ST" --version

if [ -n "${HORSEBACK_BIN:-}" ]; then BIN=$(realpath "$HORSEBACK_BIN"); else cargo build --release --quiet; BIN=$PWD/target/release/horseback; fi
WORK=$(mktemp -d /tmp/horseback-st.XXXXXX)
PORT=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
AUTH=()
SERVE_EXTRA=()
if [ -n "${HORSEBACK_TOKEN:-}" ]; then
  AUTH=(-H "Authorization: Bearer $HORSEBACK_TOKEN")
elif "$BIN" serve --help | grep -q -- '--no-auth'; then
  SERVE_EXTRA=(--no-auth)
fi
echo "work dir $WORK, port $PORT"
# The demo set gives the id-taking endpoints real horses and trials to find.
"$BIN" serve --database-url "sqlite://$WORK/st.db" --bind "127.0.0.1:$PORT" --workers 1 "${SERVE_EXTRA[@]}" >"$WORK/server.log" 2>&1 &
SERVER=$!
trap 'kill $SERVER 2>/dev/null || true; wait $SERVER 2>/dev/null || true' EXIT
for _ in $(seq 1 300); do
  curl -fsS "http://127.0.0.1:$PORT/readyz" >/dev/null 2>&1 && break
  sleep 0.2
done
curl -fsS "http://127.0.0.1:$PORT/readyz" >/dev/null

TIME_ARGS=()
[ -n "$MAX_TIME" ] && TIME_ARGS=(--max-time "$MAX_TIME")
set +e
"$ST" run "http://127.0.0.1:$PORT/openapi.json" \
  --checks not_a_server_error,status_code_conformance,content_type_conformance,response_schema_conformance,response_headers_conformance \
  --max-examples "$MAX_EXAMPLES" --workers "$WORKERS" --request-timeout 60 \
  --report junit --report-dir "$WORK/report" \
  "${AUTH[@]}" "${TIME_ARGS[@]}" "${EXTRA_ST[@]}" 2>&1 | tee "$WORK/schemathesis.txt"
STATUS=${PIPESTATUS[0]}
set -e
echo "== 5xx in the server log:"
grep -c 'status=5' "$WORK/server.log" || true
echo "== schemathesis exit status $STATUS; output in $WORK/schemathesis.txt, server log in $WORK/server.log"
exit "$STATUS"
