#!/usr/bin/env bash
# Load benchmark of the service (its targets and figures are in docs/PERFORMANCE.md):
#   1. POST /api/v1/simulate and GET /api/v1/horses/{id}: requests/s and p99 with wrk;
#   2. N trial uploads with fits: time from the first upload until all are `done`;
#   3. the server's peak resident memory (VmHWM) over the whole run.
# Authentication is on, as in production: the admin token is the one a new database's
# server prints once at its first start (or HORSEBACK_TOKEN, or `horseback token create`
# on an existing database), and the load runs with an editor token made through
# POST /api/v1/tokens (scripts/bench_lib.sh). Any wrk answer other than 2xx, any upload not
# accepted, or any trial not `done` fails the run (exit 1), so that a broken benchmark
# cannot pass unnoticed (.ci/run runs it with --tiny).
# Traffic goes to 127.0.0.1 only; every loop is bounded. Needs: curl, wrk (Debian `wrk`),
# python3.
# Usage: scripts/load.sh [--uploads N] [--duration S] [--connections "16 64"]
#                        [--database-url URL] [--tiny] [--skip-http]
#        scripts/load.sh --compare "BIN_A BIN_B" [--rounds N] [--duration S] [--connections C]
#   --database-url  the database to serve (default: a fresh SQLite file in the work dir);
#                   a database with tokens needs HORSEBACK_TOKEN (an admin's) or shell access
#   --tiny          a few seconds: 5 uploads, 1 s per wrk run at 4 connections (CI)
#   --skip-http     only the uploads
#   --compare       the HTTP part only, for each binary with authentication on and with
#                   --no-auth, each on a fresh SQLite database, the binaries alternating,
#                   --rounds times (default 2); then a table of every run, so that two
#                   builds are compared in one run under the same machine load
# HORSEBACK_BIN=path uses that binary instead of building the release one.
# HORSEBACK_FSYNC_DELAY_MS=N makes each of the server's fsyncs N ms slower (a slow disk;
# scripts/bench_lib.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
. scripts/bench_lib.sh

UPLOADS=1000
DURATION=20
CONNECTIONS="16 64"
DATABASE_URL=""
SKIP_HTTP=0
COMPARE=""
ROUNDS=2
while [ $# -gt 0 ]; do
  case "$1" in
    --compare) COMPARE=$2; shift 2 ;;
    --rounds) ROUNDS=$2; shift 2 ;;
    --uploads) UPLOADS=$2; shift 2 ;;
    --duration) DURATION=$2; shift 2 ;;
    --connections) CONNECTIONS=$2; shift 2 ;;
    --database-url) DATABASE_URL=$2; shift 2 ;;
    --tiny) UPLOADS=5; DURATION=1; CONNECTIONS=4; shift ;;
    --skip-http) SKIP_HTTP=1; shift ;;
    *) echo "unknown option $1" >&2; exit 2 ;;
  esac
done

command -v wrk >/dev/null || { echo "wrk is needed: apt-get install wrk" >&2; exit 2; }

# The horse that GET /horses/{id} reads, the /simulate body and the wrk scripts, for the
# server at BASE with the token in AUTH and TOKEN.
http_setup() {
HORSE=$(curl -fsS "${AUTH[@]}" -X POST "$BASE/horses" -H 'content-type: application/json' \
  -d '{"name":"Load test horse","breed":"Quarter Horse","mass_kg":500,"height_m":1.5}' |
  python3 -c 'import json,sys; print(json.load(sys.stdin)["id"])')

python3 - "$WORK/simulate.json" <<'EOF'
import json, math, sys
n = 240
def hump(t, peak, swing):
    t %= 1.0
    if t < 0.625:
        u = t / 0.625
        return swing + (peak - swing) * math.sin(math.pi * u) * (0.75 + 0.25 * abs(math.sin(3 * math.pi * u)))
    return swing
req = {"fs_hz": 200.0,
       "shoulder_jrf_n": [hump(i / n, 3500, 80) for i in range(n)],
       "hip_jrf_n": [hump(i / n - 0.75, 2500, 60) for i in range(n)],
       "coefficients": {"ks1": 131, "bs1": 0.8, "kh1": 225, "bh1": 5.3, "ks2": 34, "bs2": 0.9, "kh2": 225, "bh2": 8.2}}
json.dump(req, open(sys.argv[1], "w"))
EOF
cat >"$WORK/post.lua" <<EOF
wrk.method = "POST"
wrk.headers["Content-Type"] = "application/json"
$(bench_wrk_auth)
local f = io.open("$WORK/simulate.json", "r")
wrk.body = f:read("*a")
f:close()
EOF
cat >"$WORK/get.lua" <<EOF
$(bench_wrk_auth)
EOF
}

# wrk shares the 2 cores with the server; by Little's law a closed loop of C connections
# at R requests/s waits C/R on average, so both a moderate and a heavy concurrency are run.
# Each run's figures also go to WORK/http_summary.txt as `endpoint connections
# requests/s p50 p99`.
http_runs() {
  local C e
  for C in $CONNECTIONS; do
    echo "== POST /simulate (${DURATION}s, 1 wrk thread, $C connections)"
    wrk -t1 -c"$C" -d"${DURATION}s" --latency -s "$WORK/post.lua" "$BASE/simulate" | tee "$WORK/wrk_simulate_$C.txt"
    bench_check_wrk "$WORK/wrk_simulate_$C.txt"
    echo "== GET /horses/{id} (${DURATION}s, 1 wrk thread, $C connections)"
    wrk -t1 -c"$C" -d"${DURATION}s" --latency -s "$WORK/get.lua" "$BASE/horses/$HORSE" | tee "$WORK/wrk_horse_$C.txt"
    bench_check_wrk "$WORK/wrk_horse_$C.txt"
    for e in simulate horse; do
      awk -v e="$e" -v c="$C" '/Requests\/sec/ {r=$2} /^ +50%/ {p50=$2} /^ +99%/ {p99=$2} END {print e, c, r, p50, p99}' \
        "$WORK/wrk_${e}_$C.txt" >>"$WORK/http_summary.txt"
    done
  done
}

# Side by side: each binary with authentication on and off, alternating, each run on a
# fresh server and database; then one table. No uploads.
compare_binaries() {
  local all="/tmp/horseback-load-compare.$$.txt" round B A label
  : >"$all"
  for round in $(seq 1 "$ROUNDS"); do
    for B in $COMPARE; do
      for A in on off; do
        BIN=$(realpath "$B") PORT="" DATABASE_URL=""
        # The checkout a binary was built in (…/CHECKOUT/target/release/horseback).
        label=$(basename "$(dirname "$(dirname "$(dirname "$BIN")")")")
        if [ "$A" = on ]; then SERVE_ARGS=(--no-demo); else SERVE_ARGS=(--no-demo --no-auth); fi
        WORK=$(mktemp -d "/tmp/horseback-load.XXXXXX")
        DATABASE_URL="sqlite://$WORK/load.db"
        echo "== round $round: $BIN, authentication $A (work dir $WORK)"
        bench_start_server
        if [ "$A" = on ]; then
          bench_tokens editor "load bench"
        else
          TOKEN=none
          AUTH=(-H "Authorization: Bearer none")
        fi
        http_setup
        http_runs
        sed "s|^|$round $label $A |" "$WORK/http_summary.txt" >>"$all"
        kill "$SERVER" 2>/dev/null || true
        wait "$SERVER" 2>/dev/null || true
      done
    done
  done
  echo "== side by side (round, checkout, auth, endpoint, connections, requests/s, p50, p99)"
  column -t "$all"
  bench_machine
}

if [ -n "$COMPARE" ]; then
  compare_binaries
  echo "PASS"
  exit 0
fi

bench_binary
PORT=${PORT:-}
SERVE_ARGS=(--no-demo)
bench_up load editor
http_setup
[ "$SKIP_HTTP" = 1 ] && CONNECTIONS=""
http_runs

echo "== $UPLOADS trial uploads with fits"
mkdir -p "$WORK/trials"
for i in $(seq 1 "$UPLOADS"); do
  "$BIN" synth --seed "$i" --breed "Quarter Horse" --mass-kg 500 -o "$WORK/trials/$i.csv"
done
# The client must not take the cores it measures: one curl process sends all the uploads,
# 8 at a time (--parallel), and one Python process polls the horse's trial counts every
# 0.1 s. (A curl and a Python process per poll, and a curl per upload, took about 40 % of
# the 2 cores here: docs/PERFORMANCE.md, "1,000 uploads".)
TOKEN_HEADER=${AUTH[1]}
for i in $(seq 1 "$UPLOADS"); do
  printf 'url = "%s"\nheader = "%s"\nheader = "content-type: text/csv"\ndata-binary = "@%s"\noutput = "/dev/null"\nwrite-out = "%%{http_code}\\n"\nsilent\nshow-error\nnext\n' \
    "$BASE/horses/$HORSE/trials" "$TOKEN_HEADER" "$WORK/trials/$i.csv"
done | sed '$d' >"$WORK/uploads.curl"
START=$(date +%s.%N)
CPU_START=$(bench_cpu_s)
MACHINE_START=$(bench_machine_cpu_s)
# (curl reads each `data-binary` file when it reads the list, before the first upload: about
# 130 MB for 1,000 trials, from the page cache, inside "uploads answered in". A transfer that
# fails writes 000, which the check of the codes below reports.)
curl --parallel --parallel-max 8 --parallel-immediate -K "$WORK/uploads.curl" >"$WORK/upload_codes.txt" || true
UPLOADED=$(date +%s.%N)
# It prints the trials finished (done or failed), those failed, and the time it saw them.
read -r DONE FAILED END < <(python3 - "$BASE/horses/$HORSE" "$TOKEN_HEADER" "$UPLOADS" <<'PY'
import json, sys, time, urllib.request
url, header, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
name, value = header.split(": ", 1)
done = failed = 0
for _ in range(3000):
    with urllib.request.urlopen(urllib.request.Request(url, headers={name: value}), timeout=10) as r:
        c = json.load(r).get("summary", {}).get("trials", {})
    failed = c.get("failed", 0)
    done = c.get("done", 0) + failed
    if done >= n:
        break
    time.sleep(0.1)
print(done, failed, f"{time.time():.6f}")
PY
)
CPU_END=$(bench_cpu_s)
MACHINE_END=$(bench_machine_cpu_s)
echo "upload status codes: $(sort "$WORK/upload_codes.txt" | uniq -c | tr '\n' ' ')"
python3 - "$START" "$UPLOADED" "$END" "$DONE" "$UPLOADS" "$CPU_START" "$CPU_END" "$MACHINE_START" "$MACHINE_END" <<'EOF'
import sys
s, u, e, done, n, c0, c1, m0, m1 = map(float, sys.argv[1:])
print(f"uploads answered in {u - s:.2f} s; {int(done)}/{int(n)} trials finished {e - s:.2f} s after the first upload")
print(f"server CPU time meanwhile {c1 - c0:.2f} s: {(c1 - c0) / (e - s):.2f} cores busy on average")
print(f"everything else's CPU time meanwhile {(m1 - m0) - (c1 - c0):.2f} s (the load client, and whatever else ran)")
EOF
echo "failed trials: $FAILED"
echo "== server memory (kB): peak $(bench_memory_peak_kb)"
bench_machine
ACCEPTED=$(grep -c '^202$' "$WORK/upload_codes.txt" || true)
[ "$ACCEPTED" = "$UPLOADS" ] || bench_fail "$ACCEPTED of $UPLOADS uploads answered 202"
[ "$DONE" -ge "$UPLOADS" ] || bench_fail "only $DONE of $UPLOADS trials finished"
[ "$FAILED" = 0 ] || bench_fail "$FAILED trials failed"
echo "PASS"
