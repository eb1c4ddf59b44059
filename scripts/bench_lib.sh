# Shared by scripts/load.sh and scripts/match_load.sh (sourced, not run): the binary,
# a server with authentication on, its tokens obtained as an operator would, checks that
# make a broken benchmark fail, and the memory sampler.
#
# Reads: DATABASE_URL, WORK, PORT (empty: a free one), SERVE_ARGS (array).
# Sets: BIN, SERVER, BASE, ROOT, ADMIN, TOKEN, AUTH (curl arguments).

# The binary: HORSEBACK_BIN, else the release build (built now).
bench_binary() {
  if [ -n "${HORSEBACK_BIN:-}" ]; then
    BIN=$(realpath "$HORSEBACK_BIN")
  else
    cargo build --release --quiet
    BIN=$PWD/target/release/horseback
  fi
}

bench_fail() {
  echo "FAIL: $*" >&2
  [ -n "${WORK:-}" ] && [ -f "$WORK/server.log" ] && { echo "-- last lines of $WORK/server.log:" >&2; tail -20 "$WORK/server.log" >&2; }
  exit 1
}

# The usual start of a benchmark called NAME: a work dir (WORK), DATABASE_URL (default a
# fresh SQLite file in it), the server with SERVE_ARGS, a token of ROLE for the load, the
# memory sampler.
bench_up() {
  local name=$1 role=$2
  WORK=$(mktemp -d "/tmp/horseback-$name.XXXXXX")
  [ -n "${DATABASE_URL:-}" ] || DATABASE_URL="sqlite://$WORK/$name.db"
  echo "work dir $WORK, database $DATABASE_URL"
  bench_start_server
  bench_tokens "$role" "$name bench"
  bench_memory_sampler
}

# Start `horseback serve` on DATABASE_URL and wait until /readyz answers (at most 60 s).
# HORSEBACK_FSYNC_DELAY_MS=N (milliseconds, decimals allowed) makes every fsync of the
# server N ms slower, a slow disk on any machine (scripts/slow_fsync.c, built here with cc).
bench_start_server() {
  [ -n "${PORT:-}" ] || PORT=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
  ROOT="http://127.0.0.1:$PORT"
  BASE="$ROOT/api/v1"
  local preload=""
  if [ -n "${HORSEBACK_FSYNC_DELAY_MS:-}" ]; then
    cc -shared -fPIC -O2 -o "$WORK/slow_fsync.so" scripts/slow_fsync.c -ldl ||
      bench_fail "HORSEBACK_FSYNC_DELAY_MS needs a C compiler (cc) to build scripts/slow_fsync.c"
    preload="$WORK/slow_fsync.so"
    echo "every fsync of the server waits $HORSEBACK_FSYNC_DELAY_MS ms first (scripts/slow_fsync.c)"
  fi
  env ${preload:+LD_PRELOAD="$preload"} \
    "$BIN" serve --database-url "$DATABASE_URL" --bind "127.0.0.1:$PORT" "${SERVE_ARGS[@]}" >"$WORK/server.log" 2>&1 &
  SERVER=$!
  trap 'kill $SERVER 2>/dev/null || true; wait $SERVER 2>/dev/null || true' EXIT
  for _ in $(seq 1 600); do
    curl -fsS "$ROOT/readyz" >/dev/null 2>&1 && return 0
    kill -0 "$SERVER" 2>/dev/null || bench_fail "the server exited at start"
    sleep 0.1
  done
  bench_fail "the server did not answer /readyz within 60 s"
}

# The admin token, as an operator gets it: on a new database the server prints the
# first-start token once on stderr (`HORSEBACK_ADMIN_TOKEN=hb_…`); on a database that has
# tokens already, HORSEBACK_TOKEN (an admin's), else `horseback token create` on the
# database (shell access to the server is what an operator has). Then a token of ROLE
# for the load itself, made through POST /api/v1/tokens as an admin would.
bench_tokens() {
  local role=$1 name=$2
  local from="the server's first-start output"
  ADMIN=$(grep -o 'HORSEBACK_ADMIN_TOKEN=hb_[0-9a-f]*' "$WORK/server.log" | head -1 | cut -d= -f2 || true)
  if [ -z "$ADMIN" ] && [ -n "${HORSEBACK_TOKEN:-}" ]; then ADMIN=$HORSEBACK_TOKEN; from=HORSEBACK_TOKEN; fi
  if [ -z "$ADMIN" ]; then
    from="horseback token create"
    ADMIN=$("$BIN" token create --role admin --name "$name admin $$" --database-url "$DATABASE_URL" 2>/dev/null) ||
      bench_fail "no first-start token in the server's output, no HORSEBACK_TOKEN, and token create failed"
  fi
  TOKEN=$(curl -fsS -X POST "$BASE/tokens" -H "Authorization: Bearer $ADMIN" -H 'content-type: application/json' \
    -d "{\"name\": \"$name $$ $(date +%s)\", \"role\": \"$role\"}" |
    python3 -c 'import json,sys; print(json.load(sys.stdin)["token"])') || bench_fail "POST /api/v1/tokens as the admin failed"
  AUTH=(-H "Authorization: Bearer $TOKEN")
  # A request without it must be refused: the benchmark measures the service with
  # authentication on.
  local anon
  anon=$(curl -sS -o /dev/null -w '%{http_code}' "$BASE/horses")
  [ "$anon" = 401 ] || bench_fail "GET /horses without a token answered $anon, not 401: is authentication off?"
  echo "tokens: an admin's from $from; a $role token for the load from POST /api/v1/tokens"
}

# A wrk Lua line that sends the load's token.
bench_wrk_auth() {
  echo "wrk.headers[\"Authorization\"] = \"Bearer $TOKEN\""
}

# Fail when a wrk run (its output in FILE) made no request, or had any answer other than
# 2xx/3xx or any socket error: a benchmark of errors measures nothing.
bench_check_wrk() {
  local file=$1
  grep -q 'requests in' "$file" || bench_fail "wrk made no requests ($file)"
  if grep -q 'Non-2xx or 3xx responses' "$file"; then bench_fail "$(grep 'Non-2xx' "$file") ($file)"; fi
  if grep -q 'Socket errors' "$file"; then bench_fail "$(grep 'Socket errors' "$file") ($file)"; fi
}

# Sample the server's peak resident memory (VmHWM) every 0.2 s into WORK/memory.log.
bench_memory_sampler() {
  ( while kill -0 "$SERVER" 2>/dev/null; do grep -E 'VmHWM' "/proc/$SERVER/status" | tr '\n' ' '; echo; sleep 0.2; done ) >"$WORK/memory.log" 2>/dev/null &
}

bench_memory_peak_kb() {
  grep -o 'VmHWM:[^k]*' "$WORK/memory.log" | awk '{print $2}' | sort -n | tail -1
}

# The server's CPU time so far (user + system), seconds: beside a wall time it says how
# much of the machine the server got (on a shared machine, the wall time alone does not).
bench_cpu_s() {
  python3 - "$SERVER" <<'PY'
import os, sys
f = open(f"/proc/{sys.argv[1]}/stat").read().rsplit(")", 1)[1].split()
print(f"{(int(f[11]) + int(f[12])) / os.sysconf('SC_CLK_TCK'):.2f}")
PY
}

# The whole machine's busy CPU time so far (every process, from /proc/stat), seconds: minus
# the server's, what everything else took meanwhile (the load client above all), on a
# machine the client shares with the server.
bench_machine_cpu_s() {
  python3 - <<'PY'
import os
f = [int(x) for x in open("/proc/stat").readline().split()[1:]]
# user, nice, system, irq, softirq (guest time is inside user); not idle, iowait, or steal
# (time the hypervisor gave to other guests)
busy = f[0] + f[1] + f[2] + f[5] + f[6]
print(f"{busy / os.sysconf('SC_CLK_TCK'):.2f}")
PY
}

bench_machine() {
  echo "machine: $(nproc) cores; $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2); load $(cut -d' ' -f1-3 /proc/loadavg); binary $BIN"
}
