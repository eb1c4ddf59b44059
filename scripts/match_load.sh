#!/usr/bin/env bash
# Matching benchmark over 10,000 stored horses (targets: POST /matches p99 < 20 ms,
# at least 500 queries/s, server memory < 200 MB; figures go to docs/PERFORMANCE.md).
#
#   1. A release server on a fresh SQLite file (no demo).
#   2. The population, through the API as a centre would make it: 10,000 horses of six
#      breeds (masses and heights drawn per breed), and synthetic trials
#      (`horseback synth`) uploaded for 600 of them (half with back sensors, so fitted;
#      60 also on the right side); the others get breed-template predictions. The
#      per-breed recompute jobs run as the horses and trials arrive.
#   3. wrk drives POST /api/v1/matches for DURATION s at each connection count, with two
#      requests: a typical rider (soft targets, top 20) and a heavy rider for whom most
#      horses are excluded by the load ratio (all counted per rule, the default first 50
#      listed with their reasons); and the typical one again with `Accept-Encoding: gzip`,
#      as browsers and most HTTP clients send it (wrk does not by default).
#   4. The server's peak resident memory (VmHWM) over the whole run.
#
# Authentication is on: the admin token is the one the server prints at a new database's
# first start (or HORSEBACK_TOKEN, or `horseback token create`), and the load runs with
# an editor token made through POST /api/v1/tokens (scripts/bench_lib.sh). A wrk answer
# other than 2xx, an upload refused, a job failed or a match that ranks nobody fails the
# run (exit 1); .ci/run runs it with --tiny.
#
# Traffic goes to 127.0.0.1 only; every loop is bounded. Needs: curl, wrk (Debian `wrk`),
# python3. Usage: scripts/match_load.sh [--horses N] [--trials N] [--duration S]
#                   [--connections "16 64"] [--database-url URL] [--tiny]
#                   [--requests "typical heavy typical_gzip"] (also: heavy_500, the heavy rider
#                   with excluded_limit 500)
#   --database-url  the database to serve (default: a fresh SQLite file in the work dir)
#   --tiny          a few seconds: 60 horses, 12 trials, 1 s per wrk run at 4 connections
#   --existing      make no population: match over what --database-url already holds
# The requests leave soundness out (`require_sound: false`): with it, a horse needs a left
# and a right trial to be ranked, which 60 of the 10,000 have, so every request would
# exclude nearly everyone and "typical" would measure the excluded path only.
# HORSEBACK_BIN=path uses that binary instead of building the release one.
set -euo pipefail
cd "$(dirname "$0")/.."
. scripts/bench_lib.sh

HORSES=10000
TRIALS=600
DURATION=20
CONNECTIONS="16 64"
REQUESTS="typical heavy typical_gzip"
DATABASE_URL=""
EXISTING=0
while [ $# -gt 0 ]; do
  case "$1" in
    --horses) HORSES=$2; shift 2 ;;
    --trials) TRIALS=$2; shift 2 ;;
    --duration) DURATION=$2; shift 2 ;;
    --connections) CONNECTIONS=$2; shift 2 ;;
    --requests) REQUESTS=$2; shift 2 ;;
    --database-url) DATABASE_URL=$2; shift 2 ;;
    --existing) EXISTING=1; shift ;;
    --tiny) HORSES=60; TRIALS=12; DURATION=1; CONNECTIONS=4; shift ;;
    *) echo "unknown option $1" >&2; exit 2 ;;
  esac
done

command -v wrk >/dev/null || { echo "wrk is needed: apt-get install wrk" >&2; exit 2; }
bench_binary
PORT=${PORT:-}
SERVE_ARGS=(--no-demo)
bench_up match editor
export TOKEN

if [ "$EXISTING" = 0 ]; then
echo "== $HORSES horses"
START=$(date +%s.%N)
python3 - "$PORT" "$HORSES" "$TRIALS" "$WORK/with_trials.txt" <<'EOF'
import http.client, json, os, random, sys, threading, time
port, n, n_trials, out = int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
token = os.environ["TOKEN"]
# (breed, mass mean, mass sd, height mean): thesis breeds and three common at centres.
breeds = [("Thoroughbred", 520, 40, 1.63), ("Quarter Horse", 500, 45, 1.52), ("Paso Fino", 380, 30, 1.42),
          ("Haflinger", 480, 35, 1.45), ("Arab", 430, 30, 1.50), ("Fjord", 470, 35, 1.42)]
rng = random.Random(42)
horses = []
for i in range(n):
    b, m, sd, h = breeds[i % len(breeds)]
    horses.append({"name": f"Horse {i:05d}", "breed": b, "mass_kg": round(max(300, rng.gauss(m, sd)), 1),
                   "height_m": round(rng.gauss(h, 0.04), 2)} | ({} if rng.random() < 0.9 else {"height_m": None}))
ids = [None] * n
def work(k):
    c = http.client.HTTPConnection("127.0.0.1", port)
    headers = {"content-type": "application/json", "authorization": f"Bearer {token}"}
    for i in range(k, n, 4):
        body = {k2: v for k2, v in horses[i].items() if v is not None}
        # A 503 (the database busy) is retried after its Retry-After, as a client should.
        for _ in range(20):
            c.request("POST", "/api/v1/horses", json.dumps(body), headers)
            r = c.getresponse(); data = r.read()
            if r.status != 503:
                break
            time.sleep(float(r.getheader("retry-after", "1")))
        if r.status != 201:
            print(f"horse {i}: {r.status} {data[:200]!r}", file=sys.stderr)
            return
        ids[i] = json.loads(data)["id"]
ts = [threading.Thread(target=work, args=(k,)) for k in range(4)]
[t.start() for t in ts]; [t.join() for t in ts]
if None in ids:
    sys.exit(f"{ids.count(None)} of {n} horses were not made")
with open(out, "w") as f:
    # The first n_trials horses (all breeds alike) get trials: id, breed, mass, sensors, both sides.
    for i in range(n_trials):
        b = horses[i]
        # Sensors on every other horse of each breed (so every breed has fitted horses).
        f.write(f"{ids[i]}\t{b['breed']}\t{b['mass_kg']}\t{(i // len(breeds)) % 2}\t{int(i % 10 == 0)}\n")
EOF
echo "horses created in $(python3 -c "import time; print(round(time.time() - $START, 2))") s"

echo "== $TRIALS trials (and right-side trials for a tenth of them)"
mkdir -p "$WORK/trials"
N=0
while IFS=$'\t' read -r ID BREED MASS SENSORS BOTH; do
  N=$((N + 1))
  FLAGS=()
  [ "$SENSORS" = 0 ] && FLAGS+=(--no-sensors)
  "$BIN" synth --seed "$N" --breed "$BREED" --mass-kg "$MASS" "${FLAGS[@]}" -o "$WORK/trials/$N.csv"
  echo "$ID $WORK/trials/$N.csv" >>"$WORK/uploads.txt"
  if [ "$BOTH" = 1 ]; then
    "$BIN" synth --seed "$((N + 100000))" --breed "$BREED" --mass-kg "$MASS" --side right --no-sensors -o "$WORK/trials/$N-right.csv"
    echo "$ID $WORK/trials/$N-right.csv" >>"$WORK/uploads.txt"
  fi
done <"$WORK/with_trials.txt"
UP_START=$(date +%s.%N)
# A 503 (queue full) is retried after its Retry-After, as a client should.
xargs -P 4 -L 1 sh -c 'for try in 1 2 3 4 5 6 7 8 9 10; do
    code=$(curl -sS -o /dev/null -w "%{http_code}" -X POST "$0/horses/$1/trials" -H "content-type: text/csv" -H "Authorization: Bearer $TOKEN" --data-binary "@$2")
    [ "$code" != 503 ] && break; sleep 1; done; echo $code' "$BASE" <"$WORK/uploads.txt" >"$WORK/upload_codes.txt"
echo "upload status codes: $(sort "$WORK/upload_codes.txt" | uniq -c | tr '\n' ' ')"
else
  echo "== the population already in $DATABASE_URL (--existing)"
  : >"$WORK/upload_codes.txt"
  UP_START=$(date +%s.%N)
fi
# Every trial job and every recompute job finished (both counted in /metrics).
metric() { awk -v m="$1" '$1 == m {print $2}' "$WORK/metrics.txt"; }
for _ in $(seq 1 1800); do
  curl -fsS "${AUTH[@]}" "$ROOT/metrics" >"$WORK/metrics.txt"
  PENDING=0
  for M in 'horseback_jobs{status="queued"}' 'horseback_jobs{status="running"}' \
           'horseback_recompute_jobs{status="queued"}' 'horseback_recompute_jobs{status="running"}'; do
    PENDING=$((PENDING + $(metric "$M")))
  done
  [ "$PENDING" = 0 ] && break
  sleep 0.5
done
[ "$PENDING" = 0 ] || bench_fail "$PENDING jobs still pending after 15 minutes"
echo "trials processed and predictions recomputed $(python3 -c "import time; print(round(time.time() - $UP_START, 2))") s after the first upload"
grep -E '^horseback_(recompute_)?jobs' "$WORK/metrics.txt" || true
FAILED_JOBS=$(( $(metric 'horseback_jobs{status="failed"}') + $(metric 'horseback_recompute_jobs{status="failed"}') ))
[ "$FAILED_JOBS" = 0 ] || bench_fail "$FAILED_JOBS jobs failed"
REFUSED=$(grep -vc '^20[12]$' "$WORK/upload_codes.txt" || true)
[ "$REFUSED" = 0 ] || bench_fail "$REFUSED uploads were not accepted: $(sort "$WORK/upload_codes.txt" | uniq -c | tr '\n' ' ')"
curl -fsS "${AUTH[@]}" "$BASE/breeds" | python3 -c '
import json, sys
for b in json.load(sys.stdin):
    print("  breed %-14s horses %5d  fitted %4d  source %s" % (b["breed_key"], b["horses"], b["fitted_horses"], b["source"]))'

cat >"$WORK/typical.json" <<'EOF'
{"rider": {"mass_kg": 70}, "needs": {"dynamic_load_factor": {"min": 1.0, "max": 1.4}, "range_n": {"min": 20, "max": 60},
 "stride_frequency_hz": {"min": 0.8, "max": 1.0}, "horse_height_m": {"max": 1.65}, "require_sound": false}, "limit": 20}
EOF
cat >"$WORK/heavy.json" <<'EOF'
{"rider": {"mass_kg": 105}, "needs": {"peak_force_n": {"min": 900}, "max_load_ratio": 0.2, "require_sound": false}, "limit": 20}
EOF
# The heavy rider with the most exclusions listed that a request may ask for (500), to
# compare with the default 50 in the same run.
cat >"$WORK/heavy_500.json" <<'EOF'
{"rider": {"mass_kg": 105}, "needs": {"peak_force_n": {"min": 900}, "max_load_ratio": 0.2, "require_sound": false}, "limit": 20, "excluded_limit": 500}
EOF
echo "== server memory once the population is made and every job ran (kB): $(grep -E 'VmHWM|VmRSS' /proc/$SERVER/status | tr -s ' \n' ' ')"
echo "== one answer of each (items, ranked_total, excluded total, excluded listed, bytes):"
for R in typical heavy heavy_500; do
  curl -fsS "${AUTH[@]}" -X POST "$BASE/matches" -H 'content-type: application/json' --data-binary "@$WORK/$R.json" -o "$WORK/answer_$R.json"
  python3 - "$R" "$WORK/answer_$R.json" "$( [ "$EXISTING" = 1 ] && echo 0 || echo "$HORSES")" <<'PY' || bench_fail "the $R match answer is not what it should be"
import json, os, sys
name, path, horses = sys.argv[1], sys.argv[2], int(sys.argv[3])
a = json.load(open(path))
e = a["excluded"]
print(f"  {name}: {len(a['items'])} items of {a['ranked_total']} ranked; {e['total']} excluded, {len(e['horses'])} listed; {os.path.getsize(path):,} bytes")
assert horses == 0 or a["ranked_total"] + e["total"] == horses, "a horse is neither ranked nor excluded"
assert len(a["items"]) == min(a["ranked_total"], 20), "not the top 20"
assert len(e["horses"]) == min(e["total"], e["limit"]), "the excluded list is not bounded by its limit"
assert sum(c["count"] for c in e["by_reason"]) >= e["total"], "the counts per rule miss horses"
PY
done
for R in typical heavy heavy_500 typical_gzip; do
  BODY=$R; [ "$R" = typical_gzip ] && BODY=typical
  cat >"$WORK/$R.lua" <<EOF
wrk.method = "POST"
wrk.headers["Content-Type"] = "application/json"
$( [ "$R" = typical_gzip ] && echo 'wrk.headers["Accept-Encoding"] = "gzip"' )
$(bench_wrk_auth)
local f = io.open("$WORK/$BODY.json", "r")
wrk.body = f:read("*a")
f:close()
EOF
done
for C in $CONNECTIONS; do
  for R in $REQUESTS; do
    echo "== POST /matches ($R rider, ${DURATION}s, 1 wrk thread, $C connections)"
    wrk -t1 -c"$C" -d"${DURATION}s" --latency -s "$WORK/$R.lua" "$BASE/matches" | tee "$WORK/wrk_${R}_$C.txt"
    bench_check_wrk "$WORK/wrk_${R}_$C.txt"
  done
done
echo "== server memory at the end (kB): $(grep -E 'VmHWM|VmRSS' /proc/$SERVER/status | tr -s ' \n' ' ')"
echo "== server memory (kB): peak $(bench_memory_peak_kb)"
bench_machine
echo "PASS"
