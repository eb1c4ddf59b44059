#!/usr/bin/env bash
# Soak test: CONNECTIONS concurrent clients mixing uploads, reads and matches for
# DURATION seconds against the release binary on a fresh database (demo set loaded, a small
# queue limit so that backpressure shows). Passes when no answer is a 5xx other than a 503
# that carries Retry-After. Prints p50/p90/p99 latency and the answers by status; results
# go to docs/RELIABILITY.md.
#
# Usage: scripts/soak.sh [--duration 60] [--connections 64] [--queue-limit 40] [--threads 2]
#                        [--database-url URL]
#   --database-url  the database to serve, empty of horses (default: a fresh SQLite file in
#                   the work dir); a PostgreSQL one, e.g. a fresh schema:
#                   postgres://u:p@127.0.0.1:5432/db?options=-c%20search_path%3Dsoak
# Needs: wrk (Debian/Ubuntu: apt-get install wrk; macOS: brew install wrk; or build it from
# https://github.com/wg/wrk), curl, python3.
# HORSEBACK_BIN=path uses that binary instead of building the release one.
# Auth is on: the admin token is the one the server prints at the new database's first
# start, and the clients use an editor token made with it through POST /api/v1/tokens
# (scripts/bench_lib.sh). `--no-auth` runs the server without authentication instead.
set -euo pipefail
cd "$(dirname "$0")/.."
. scripts/bench_lib.sh

DURATION=60
CONNECTIONS=64
QUEUE_LIMIT=40
THREADS=2
NO_AUTH=0
DATABASE_URL=""
while [ $# -gt 0 ]; do
  case "$1" in
    --duration) DURATION=$2; shift 2 ;;
    --connections) CONNECTIONS=$2; shift 2 ;;
    --queue-limit) QUEUE_LIMIT=$2; shift 2 ;;
    --threads) THREADS=$2; shift 2 ;;
    --no-auth) NO_AUTH=1; shift ;;
    --database-url) DATABASE_URL=$2; shift 2 ;;
    *) echo "unknown option $1" >&2; exit 2 ;;
  esac
done
command -v wrk >/dev/null || { echo "wrk is needed: apt-get install wrk (or brew install wrk)" >&2; exit 2; }

bench_binary
WORK=$(mktemp -d /tmp/horseback-soak.XXXXXX)
[ -n "$DATABASE_URL" ] || DATABASE_URL="sqlite://$WORK/soak.db"
echo "database $DATABASE_URL"
PORT=""
SERVE_ARGS=(--workers 2 --queue-limit "$QUEUE_LIMIT")
[ "$NO_AUTH" = 1 ] && SERVE_ARGS+=(--no-auth)
bench_start_server
echo "work dir $WORK, port $PORT"
CURL_AUTH=()
if [ "$NO_AUTH" = 0 ]; then
  bench_tokens editor soak
  CURL_AUTH=("${AUTH[@]}")
  export HORSEBACK_TOKEN=$TOKEN
else
  unset HORSEBACK_TOKEN
fi
BASE=$ROOT
# Wait for the demo set's trials to be processed, so that reads and matches find data.
for _ in $(seq 1 300); do
  Q=$(curl -fsS "${CURL_AUTH[@]}" "$BASE/readyz" | python3 -c 'import json,sys; print(json.load(sys.stdin).get("queue_depth", 0))')
  [ "$Q" = 0 ] && break
  sleep 1
done
# A horse with a processed trial, for the reads.
read -r HORSE TRIAL < <(python3 - "$BASE" "${HORSEBACK_TOKEN:-}" <<'PY'
import json, sys, time, urllib.request
base, token = sys.argv[1], sys.argv[2]
def get(path):
    req = urllib.request.Request(base + path, headers={"Authorization": f"Bearer {token}"} if token else {})
    return json.load(urllib.request.urlopen(req))
for _ in range(120):
    for h in get("/api/v1/horses?limit=50")["items"]:
        done = get(f"/api/v1/horses/{h['id']}/trials?status=done&limit=1")["items"]
        if done:
            print(h["id"], done[0]["id"])
            sys.exit(0)
    time.sleep(1)
sys.exit("no processed demo trial after 120 s")
PY
)
echo "reads use horse $HORSE, trial $TRIAL"
"$BIN" synth --seed 77 --breed "Quarter Horse" --mass-kg 500 -o "$WORK/trial.csv"

cat >"$WORK/soak.lua" <<LUA
-- A mix per request: 20% uploads (distinct bytes: a numbered comment line first),
-- 40% reads of a horse, a trial, a list; 20% matches; 20% trial series.
local horse, trial = "$HORSE", "$TRIAL"
local f = io.open("$WORK/trial.csv", "r"); local csv = f:read("*a"); f:close()
local token = os.getenv("HORSEBACK_TOKEN")
local match = '{"rider": {"mass_kg": 62}, "needs": {"peak_force_n": {"min": 500}, "max_load_ratio": 0.2, "require_sound": false}}'
local threads = {}
local n = 0
function setup(thread) thread:set("id", #threads); table.insert(threads, thread) end
-- `id` is set in each thread by setup() (thread:set makes it a global there).
function init(args) counts = {}; retry_missing = 0 end
local function hdr(ct)
  local h = {}
  if ct then h["Content-Type"] = ct end
  if token and token ~= "" then h["Authorization"] = "Bearer " .. token end
  return h
end
function request()
  n = n + 1
  local r = math.random(100)
  if r <= 20 then
    return wrk.format("POST", "/api/v1/horses/" .. horse .. "/trials", hdr("text/csv"),
      "# soak " .. id .. "-" .. n .. "\n" .. csv)
  elseif r <= 35 then return wrk.format("GET", "/api/v1/horses/" .. horse, hdr())
  elseif r <= 50 then return wrk.format("GET", "/api/v1/trials/" .. trial, hdr())
  elseif r <= 60 then return wrk.format("GET", "/api/v1/horses?limit=50", hdr())
  elseif r <= 80 then return wrk.format("POST", "/api/v1/matches", hdr("application/json"), match)
  else return wrk.format("GET", "/api/v1/trials/" .. trial .. "/series", hdr()) end
end
function response(status, headers, body)
  counts[status] = (counts[status] or 0) + 1
  if status == 503 and headers["Retry-After"] == nil and headers["retry-after"] == nil then
    retry_missing = retry_missing + 1
  end
end
function done(summary, latency, requests)
  local total, missing = {}, 0
  for _, t in ipairs(threads) do
    local c = t:get("counts")
    for s, k in pairs(c) do total[s] = (total[s] or 0) + k end
    missing = missing + t:get("retry_missing")
  end
  local parts = {}
  for s, k in pairs(total) do table.insert(parts, string.format("%d=%d", s, k)) end
  table.sort(parts)
  io.write(string.format("SOAK statuses %s\n", table.concat(parts, " ")))
  io.write(string.format("SOAK 503_without_retry_after %d\n", missing))
  io.write(string.format("SOAK requests %d errors connect=%d read=%d write=%d timeout=%d\n",
    summary.requests, summary.errors.connect, summary.errors.read, summary.errors.write, summary.errors.timeout))
  for _, p in ipairs({50, 90, 99, 99.9}) do
    io.write(string.format("SOAK p%s %.1f ms\n", p, latency:percentile(p) / 1000))
  end
  io.write(string.format("SOAK max %.1f ms\n", latency.max / 1000))
end
LUA

( while kill -0 $SERVER 2>/dev/null; do grep -E 'VmHWM' /proc/$SERVER/status; sleep 1; done ) >"$WORK/memory.log" 2>/dev/null &
echo "== $CONNECTIONS connections, $THREADS wrk threads, ${DURATION}s, queue limit $QUEUE_LIMIT"
wrk -t"$THREADS" -c"$CONNECTIONS" -d"${DURATION}s" --timeout 30s --latency -s "$WORK/soak.lua" "$BASE" | tee "$WORK/wrk.txt"
curl -fsS "$BASE/healthz" >/dev/null && echo "== healthz ok after the soak"
echo "== peak server memory: $(tail -1 "$WORK/memory.log")"
echo "== 5xx other than 503 logged by the server: $(grep 'status=5' "$WORK/server.log" | grep -vc 'status=503' || true)"
FIVE=$(grep '^SOAK statuses' "$WORK/wrk.txt" | tr ' ' '\n' | grep -E '^5[0-9][0-9]=' | grep -v '^503=' || true)
MISSING=$(awk '/^SOAK 503_without_retry_after/ {print $3}' "$WORK/wrk.txt")
if [ -n "$FIVE" ] || [ "${MISSING:-0}" != 0 ]; then
  echo "FAIL: 5xx other than 503 ($FIVE) or 503 without Retry-After ($MISSING)"; exit 1
fi
echo "PASS: no 5xx except 503 with Retry-After"
