#!/usr/bin/env bash
# Crash test: kill -9 the server at random moments while TRIALS trials are being
# uploaded and processed, restart it, KILLS times. Then: every upload answered 202 (or 200,
# the same bytes already stored) ends `done` or `failed` with a reason, each trial has
# exactly one processing job and at most one result, and the database passes
# `PRAGMA integrity_check` (SQLite) or `pg_amcheck` (PostgreSQL). Every 25th upload is a
# trot, which must end `failed` with its reason. Results go to docs/RELIABILITY.md.
#
# Usage: scripts/crash_test.sh [--trials 200] [--kills 10] [--workers 2] [--seed 1]
#                              [--lease-s 5] [--database-url URL] [--no-auth]
#   --database-url  an empty database (default: a fresh SQLite file in the work dir); for
#                   PostgreSQL, e.g. a fresh schema of a test server (scripts/pg_test_server.sh):
#                   postgres://u:p@127.0.0.1:PORT/db?options=-c%20search_path%3Dcrash
#                   The checks at the end read it with psql; pg_amcheck runs as the
#                   superuser HORSEBACK_CRASH_PG_SUPERUSER (default postgres) when it can.
#   --lease-s       the job lease (`--job-lease-s`): a killed server's running jobs go back
#                   to the queue when their lease runs out, so a short one keeps the run short.
# HORSEBACK_BIN=path uses that binary instead of building the release one.
# Auth is on: an admin token is made on the new database (`horseback token create`) before
# the first start and sent as `Authorization: Bearer …`. `--no-auth` runs without it.
# Needs: python3, a release build (made here); psql for PostgreSQL.
set -euo pipefail
cd "$(dirname "$0")/.."

TRIALS=200
KILLS=10
WORKERS=2
SEED=1
LEASE=5
DATABASE_URL=""
NO_AUTH=0
while [ $# -gt 0 ]; do
  case "$1" in
    --trials) TRIALS=$2; shift 2 ;;
    --kills) KILLS=$2; shift 2 ;;
    --workers) WORKERS=$2; shift 2 ;;
    --seed) SEED=$2; shift 2 ;;
    --lease-s) LEASE=$2; shift 2 ;;
    --database-url) DATABASE_URL=$2; shift 2 ;;
    --no-auth) NO_AUTH=1; shift ;;
    *) echo "unknown option $1" >&2; exit 2 ;;
  esac
done

if [ -n "${HORSEBACK_BIN:-}" ]; then BIN=$(realpath "$HORSEBACK_BIN"); else cargo build --release --quiet; BIN=$PWD/target/release/horseback; fi
WORK=$(mktemp -d /tmp/horseback-crash.XXXXXX)
[ -n "$DATABASE_URL" ] || DATABASE_URL="sqlite://$WORK/crash.db"
echo "work dir $WORK, database $DATABASE_URL"
EXTRA=""
if [ "$NO_AUTH" = 1 ]; then
  EXTRA="--no-auth"
  unset HORSEBACK_TOKEN
else
  HORSEBACK_TOKEN=$("$BIN" token create --role admin --name "crash test $$" --database-url "$DATABASE_URL")
  export HORSEBACK_TOKEN
fi

echo "== making $TRIALS synthetic trials"
mkdir -p "$WORK/trials"
for i in $(seq 1 "$TRIALS"); do
  "$BIN" synth --seed $((1000 + i)) --breed "Quarter Horse" --mass-kg 500 -o "$WORK/trials/$i.csv"
done

python3 - "$BIN" "$WORK" "$TRIALS" "$KILLS" "$WORKERS" "$SEED" "$EXTRA" "$DATABASE_URL" "$LEASE" <<'PY'
import http.client, json, os, random, signal, sqlite3, subprocess, sys, threading, time
import glob, shutil, urllib.parse

BIN, WORK, TRIALS, KILLS, WORKERS, SEED, EXTRA, DATABASE_URL, LEASE = sys.argv[1:10]
POSTGRES = DATABASE_URL.startswith(("postgres://", "postgresql://"))
TRIALS, KILLS, WORKERS = int(TRIALS), int(KILLS), int(WORKERS)
rng = random.Random(int(SEED))
rng_up = random.Random(int(SEED) + 1)
# Seconds an uploader may wait between uploads (0: bursts).
PACE = 0.0
TOKEN = os.environ.get("HORSEBACK_TOKEN")
HEADERS = {"Authorization": f"Bearer {TOKEN}"} if TOKEN else {}

class Server:
    def __init__(self):
        args = [BIN, "serve", "--database-url", DATABASE_URL, "--bind", "127.0.0.1:0",
                "--no-demo", "--workers", str(WORKERS), "--log", "warn",
                "--job-lease-s", LEASE] + ([EXTRA] if EXTRA else [])
        self.p = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=open(os.path.join(WORK, "server.log"), "a"), text=True)
        for line in self.p.stdout:
            if line.startswith("horseback listening on http://"):
                self.addr = line.strip().split("http://", 1)[1]
                break
        else:
            raise SystemExit("the server did not start: see server.log")
        threading.Thread(target=lambda: [None for _ in self.p.stdout], daemon=True).start()
        host, port = self.addr.rsplit(":", 1)
        self.host, self.port = host, int(port)

    def kill9(self):
        self.p.send_signal(signal.SIGKILL)
        self.p.wait()

state = {"server": None}
lock = threading.Lock()

def request(method, path, body=None, ctype=None, timeout=60):
    s = state["server"]
    c = http.client.HTTPConnection(s.host, s.port, timeout=timeout)
    h = dict(HEADERS)
    if ctype:
        h["Content-Type"] = ctype
    c.request(method, path, body=body, headers=h)
    r = c.getresponse()
    data = r.read()
    c.close()
    return r.status, data

state["server"] = Server()
st, body = request("POST", "/api/v1/horses", json.dumps({"name": "Crash test", "breed": "Quarter Horse", "mass_kg": 500}), "application/json")
assert st == 201, (st, body)
horse = json.loads(body)["id"]

accepted = {}      # file index -> trial id (answered 202 or 200)
unanswered = 0     # requests cut off by a kill (retried)
others = {}        # other statuses seen
todo = []

def uploader():
    global unanswered
    while True:
        with lock:
            if not todo:
                return
            i = todo.pop(0)
        data = open(os.path.join(WORK, "trials", f"{i}.csv"), "rb").read()
        while True:
            try:
                # Every 25th trial is a trot, which the model refuses: it must end
                # `failed` with that reason, also across the kills.
                query = "?gait=trot" if i % 25 == 0 else ""
                st, body = request("POST", f"/api/v1/horses/{horse}/trials{query}", data, "text/csv")
            except Exception:
                with lock:
                    unanswered += 1
                time.sleep(0.2)
                continue
            if st in (200, 202):
                tid = json.loads(body).get("trial_id") or json.loads(body).get("id")
                with lock:
                    accepted[i] = tid
                # Paced, so that the uploads span the kills.
                time.sleep(rng_up.uniform(0, PACE))
                break
            with lock:
                others[st] = others.get(st, 0) + 1
            if st == 503:
                time.sleep(0.5)
                continue
            raise SystemExit(f"upload {i}: {st} {body[:300]!r}")

# KILLS rounds: each uploads its share of the trials in a burst from 4 clients, and the
# server is killed at a random moment of the round (mid-upload or mid-processing), then
# restarted; the cut-off uploads are sent again to the new server.
t0 = time.time()
kill_log = []
per_round = -(-TRIALS // KILLS)
for k in range(KILLS):
    with lock:
        batch = list(range(k * per_round + 1, min(TRIALS, (k + 1) * per_round) + 1))
        todo.extend(batch)
    threads = [threading.Thread(target=uploader) for _ in range(4)]
    for t in threads:
        t.start()
    time.sleep(rng.uniform(0.02, 0.8))
    try:
        st, body = request("GET", f"/api/v1/horses/{horse}", timeout=5)
        c = json.loads(body)["summary"]["trials"]
        depth = f"queued {c.get('queued')}, running {c.get('running')}, done {c.get('done')}, failed {c.get('failed')}"
    except Exception:
        depth = "?"
    with lock:
        n = len(accepted)
    state["server"].kill9()
    kill_log.append({"at_s": round(time.time() - t0, 1), "uploads_answered": n, "trials": depth})
    print(f"kill -9 #{k + 1} at {time.time() - t0:.1f}s: {n} uploads answered, {depth}", flush=True)
    state["server"] = Server()
    for t in threads:
        t.join()

print(f"all {TRIALS} uploads answered after {time.time() - t0:.1f}s ({unanswered} cut off by kills and retried; other answers {others})", flush=True)

deadline = time.time() + 1800
while True:
    st, body = request("GET", f"/api/v1/horses/{horse}/trials?limit=500")
    items = json.loads(body)["items"]
    pending = [t for t in items if t["status"] not in ("done", "failed")]
    if not pending:
        break
    if time.time() > deadline:
        raise SystemExit(f"{len(pending)} trials unfinished after 30 min")
    time.sleep(1)
print(f"all trials finished after {time.time() - t0:.1f}s", flush=True)
state["server"].p.send_signal(signal.SIGTERM)
state["server"].p.wait(timeout=60)

problems = []
ids = {t["id"]: t for t in items}
for i, tid in accepted.items():
    t = ids.get(tid)
    if t is None:
        problems.append(f"upload {i}: trial {tid} answered 202 but is not listed")
    elif t["status"] == "failed" and not t.get("error"):
        problems.append(f"trial {tid} failed without a reason")
for i, tid in accepted.items():
    t = ids.get(tid)
    want = "failed" if i % 25 == 0 else "done"
    if t is not None and t["status"] != want:
        problems.append(f"upload {i}: trial {tid} is {t['status']}, expected {want}: {t.get('error')}")
if len(set(accepted.values())) != len(accepted):
    problems.append("two uploads got the same trial id")
if len(items) != len(accepted):
    problems.append(f"{len(items)} trials stored, {len(accepted)} uploads accepted")

def cast(v):
    try:
        return int(v)
    except ValueError:
        return v

if POSTGRES:
    # psql takes the same URL (its `options` carry the schema); rows come back as
    # tab-separated lines.
    def q(sql):
        out = subprocess.run(["psql", DATABASE_URL, "-XAtq", "-F", "\t", "-v", "ON_ERROR_STOP=1", "-c", sql],
                             check=True, capture_output=True, text=True).stdout
        return [tuple(cast(c) for c in line.split("\t")) for line in out.splitlines() if line]
    u = urllib.parse.urlsplit(DATABASE_URL)
    su = os.environ.get("HORSEBACK_CRASH_PG_SUPERUSER", "postgres")
    # Debian keeps pg_amcheck beside the server, not on PATH.
    amcheck = shutil.which("pg_amcheck") or next(iter(sorted(glob.glob("/usr/lib/postgresql/*/bin/pg_amcheck"), reverse=True)), "pg_amcheck")
    am = subprocess.run([amcheck, "-h", u.hostname or "127.0.0.1", "-p", str(u.port or 5432), "-U", su,
                         "--install-missing", "--heapallindexed", "-d", u.path.lstrip("/")],
                        capture_output=True, text=True)
    if am.returncode == 0:
        integrity = [("ok",)]
    elif "permission denied" in am.stderr or "authentication failed" in am.stderr or "not found" in am.stderr:
        integrity = [(f"not checked: {am.stderr.strip()[:200]}",)]
    else:
        integrity = [(f"pg_amcheck: {(am.stdout + am.stderr).strip()[:500]}",)]
        problems.append(f"integrity: {integrity}")
else:
    db = sqlite3.connect(DATABASE_URL.split("sqlite://", 1)[1].split("?", 1)[0])
    integrity = db.execute("PRAGMA integrity_check").fetchall()
    if integrity != [("ok",)]:
        problems.append(f"integrity_check: {integrity}")
    q = lambda sql: db.execute(sql).fetchall()
jobs_per_trial = q("SELECT trial_id, count(*) FROM jobs WHERE kind = 'process_trial' GROUP BY trial_id HAVING count(*) != 1")
if jobs_per_trial:
    problems.append(f"trials with other than one processing job: {jobs_per_trial[:5]}")
unfinished = q("SELECT count(*) FROM jobs WHERE kind = 'process_trial' AND status NOT IN ('done', 'failed')")[0][0]
if unfinished:
    problems.append(f"{unfinished} processing jobs unfinished")
mismatch = q("SELECT count(*) FROM trials t JOIN jobs j ON j.trial_id = t.id AND j.kind = 'process_trial' WHERE t.status != j.status")[0][0]
if mismatch:
    problems.append(f"{mismatch} trials whose status differs from their job's")
done_without = q("SELECT count(*) FROM trials t LEFT JOIN trial_results r ON r.trial_id = t.id WHERE t.status = 'done' AND r.trial_id IS NULL")[0][0]
if done_without:
    problems.append(f"{done_without} done trials without a result")
failed_with = q("SELECT count(*) FROM trials t JOIN trial_results r ON r.trial_id = t.id WHERE t.status = 'failed'")[0][0]
if failed_with:
    problems.append(f"{failed_with} failed trials with a result")
attempts = dict(q("SELECT attempts, count(*) FROM jobs WHERE kind = 'process_trial' GROUP BY attempts"))
status = dict(q("SELECT status, count(*) FROM trials GROUP BY status"))
uploads = q("SELECT count(*) FROM trial_uploads")[0][0]
summary = {"trials": TRIALS, "kills": KILLS, "accepted": len(accepted), "stored": len(items),
           "uploads_stored": uploads, "status": status, "job_attempts": attempts,
           "cut_off_requests_retried": unanswered, "other_answers": others,
           "backend": "postgres" if POSTGRES else "sqlite",
           "integrity_check": integrity[0][0], "seconds": round(time.time() - t0, 1),
           "kills_at": kill_log, "problems": problems}
print(json.dumps(summary, indent=1))
json.dump(summary, open(os.path.join(WORK, "summary.json"), "w"), indent=1)
sys.exit(1 if problems else 0)
PY
