#!/usr/bin/env bash
# Property-based API testing with schemathesis (PyPI) against /openapi.json of a running
# server on a fresh temporary database with the demo set, as an admin, with every check
# (`--checks all`, said in scripts/schemathesis.toml): no 5xx; every answer's status, content type, headers and body as the
# document says; every schema-valid request accepted (positive_data_acceptance) and every
# schema-invalid one refused (negative_data_rejection). The few places where a check
# cannot hold are configured narrowly in scripts/schemathesis.toml, each with its reason.
# Results go to docs/RELIABILITY.md ("schemathesis").
#
# Usage: scripts/schemathesis.sh [--max-examples N] [--max-time S] [--workers W]
#                               [--database-url URL] [extra schemathesis args]
#   --database-url  an empty database to serve (default: a fresh SQLite file in the work
#                   dir); for PostgreSQL, e.g. a fresh schema:
#                   postgres://u:p@127.0.0.1:5432/db?options=-c%20search_path%3Dst
# HORSEBACK_BIN=path uses that binary instead of building the release one.
# Auth: an admin token is made on the temporary database before the server starts
# (`horseback token create --role admin --name st`) and sent as `Authorization: Bearer …`.
# Needs: python3 with venv; schemathesis is installed into target/venv-schemathesis/ (or set
# SCHEMATHESIS=/path/to/schemathesis).
set -euo pipefail
cd "$(dirname "$0")/.."

MAX_EXAMPLES=30
MAX_TIME=""
WORKERS=2
EXTRA_ST=()
DB=""
while [ $# -gt 0 ]; do
  case "$1" in
    --max-examples) MAX_EXAMPLES=$2; shift 2 ;;
    --max-time) MAX_TIME=$2; shift 2 ;;
    --workers) WORKERS=$2; shift 2 ;;
    --database-url) DB=$2; shift 2 ;;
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
[ -n "$DB" ] || DB="sqlite://$WORK/st.db"
PORT=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
echo "work dir $WORK, port $PORT, database $DB"
# The token first: the database is empty of horses, so the server still loads the demo set,
# which gives the id-taking endpoints real horses and trials to find.
TOKEN=$("$BIN" token create --role admin --name st --database-url "$DB" 2>"$WORK/token.txt")
# At most 4 GB of address space: a request that makes the server allocate without bound
# then ends the server (and the run shows it) instead of the machine's memory.
# The brake on failed sign-ins (README "Access") is opened wide: schemathesis sends a bad
# token to every operation to check its 401, and after ten the brake would rightly answer
# 429 instead. The brake itself is tests/it/auth/brake.rs's.
( ulimit -v 4000000; exec "$BIN" serve --database-url "$DB" --bind "127.0.0.1:$PORT" --workers 1 \
    --auth-brake-burst 1000000 --auth-brake-per-minute 1000000 ) >"$WORK/server.log" 2>&1 &
SERVER=$!
trap 'kill $SERVER 2>/dev/null || true; wait $SERVER 2>/dev/null || true' EXIT
for _ in $(seq 1 300); do
  curl -fsS "http://127.0.0.1:$PORT/readyz" >/dev/null 2>&1 && break
  sleep 0.2
done
curl -fsS "http://127.0.0.1:$PORT/readyz" >/dev/null

# Real ids for scripts/schemathesis.toml: a demo horse, one of its processed trials and
# that trial's job (the one worker processes the demo's trials after the start).
api() { curl -fsS -H "Authorization: Bearer $TOKEN" "http://127.0.0.1:$PORT$1"; }
field() { python3 -c 'import json, sys; items = json.load(sys.stdin)["items"]; print(items[0][sys.argv[1]] if items else "")' "$1"; }
export ST_HORSE_ID ST_TRIAL_ID ST_JOB_ID
ST_HORSE_ID=""
ST_TRIAL_ID=""
for _ in $(seq 1 600); do
  [ -n "$ST_HORSE_ID" ] || ST_HORSE_ID=$(api "/api/v1/horses?limit=1" | field id || true)
  [ -n "$ST_HORSE_ID" ] && ST_TRIAL_ID=$(api "/api/v1/horses/$ST_HORSE_ID/trials?status=done&limit=1" | field id || true)
  [ -n "$ST_TRIAL_ID" ] && break
  sleep 0.5
done
[ -n "$ST_TRIAL_ID" ] || { echo "no processed demo trial after 5 minutes" >&2; exit 1; }
ST_JOB_ID=$(api "/api/v1/horses/$ST_HORSE_ID/trials?status=done&limit=1" | field job_id)
# A rider (the demo has none), with a session on the demo horse and a saved match, so the
# rider operations reach a real one too.
export ST_RIDER_ID
ST_RIDER_ID=$(curl -fsS -H "Authorization: Bearer $TOKEN" -H 'Content-Type: application/json' \
  -d '{"name": "S. T.", "mass_kg": 45, "needs": {"intensity": "gentle"}}' \
  "http://127.0.0.1:$PORT/api/v1/riders" | python3 -c 'import json, sys; print(json.load(sys.stdin)["id"])')
curl -fsS -o /dev/null -H "Authorization: Bearer $TOKEN" -H 'Content-Type: application/json' \
  -d "{\"horse_id\": \"$ST_HORSE_ID\", \"date\": \"2026-01-05\", \"minutes\": 30, \"outcome\": 4}" \
  "http://127.0.0.1:$PORT/api/v1/riders/$ST_RIDER_ID/sessions"
curl -fsS -o /dev/null -X POST -H "Authorization: Bearer $TOKEN" \
  "http://127.0.0.1:$PORT/api/v1/riders/$ST_RIDER_ID/matches?save=true"
echo "horse $ST_HORSE_ID, trial $ST_TRIAL_ID, job $ST_JOB_ID, rider $ST_RIDER_ID"

TIME_ARGS=()
[ -n "$MAX_TIME" ] && TIME_ARGS=(--max-time "$MAX_TIME")
set +e
"$ST" --config-file scripts/schemathesis.toml run "http://127.0.0.1:$PORT/openapi.json" \
  --max-examples "$MAX_EXAMPLES" --workers "$WORKERS" --request-timeout 60 \
  --report junit --report-dir "$WORK/report" \
  -H "Authorization: Bearer $TOKEN" "${TIME_ARGS[@]}" "${EXTRA_ST[@]}" 2>&1 | tee "$WORK/schemathesis.txt"
STATUS=${PIPESTATUS[0]}
set -e
echo "== 5xx in the server log:"
grep -c 'status=5' "$WORK/server.log" || true
echo "== schemathesis exit status $STATUS; output in $WORK/schemathesis.txt, JUnit report in $WORK/report, server log in $WORK/server.log"
exit "$STATUS"
