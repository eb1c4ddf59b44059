#!/usr/bin/env bash
# Fuzz the CSV and JSON trial parsers (horseback::ingest::parse_csv / parse_json) with
# cargo-fuzz (libFuzzer). Not run in CI: results go to docs/RELIABILITY.md.
#
# Usage: scripts/fuzz.sh [--seconds N] [--target csv_trial|json_trial|all] [--jobs J]
#   default: 600 s per target, both targets one after the other, 1 job (the machine is shared).
# Needs: cargo-fuzz (installed here from crates.io when missing) and a nightly toolchain;
# without nightly, RUSTC_BOOTSTRAP=1 lets the stable compiler accept the -Z flags that
# cargo-fuzz passes (used automatically when `rustup run nightly` is not available).
# Crashes land in fuzz/artifacts/<target>/; reproduce one with
#   cargo +nightly fuzz run <target> fuzz/artifacts/<target>/crash-...
set -euo pipefail
cd "$(dirname "$0")/.."

SECONDS_PER_TARGET=600
TARGETS="csv_trial json_trial"
JOBS=1
while [ $# -gt 0 ]; do
  case "$1" in
    --seconds) SECONDS_PER_TARGET=$2; shift 2 ;;
    --target) [ "$2" = all ] || TARGETS=$2; shift 2 ;;
    --jobs) JOBS=$2; shift 2 ;;
    *) echo "unknown option $1" >&2; exit 2 ;;
  esac
done

command -v cargo-fuzz >/dev/null || cargo install cargo-fuzz
if rustup run nightly rustc --version >/dev/null 2>&1; then
  FUZZ=(cargo +nightly fuzz)
else
  echo "no nightly toolchain: using the stable one with RUSTC_BOOTSTRAP=1" >&2
  export RUSTC_BOOTSTRAP=1
  FUZZ=(cargo fuzz)
fi

# Seed corpora: small valid trials in both forms, plus the hostile upload corpus.
python3 - <<'PY'
import json, math, os, glob
def trial(n=40, fs=100.0):
    t = [i / fs for i in range(n)]
    fz = [max(0.0, 900 * math.sin(math.pi * i / (n / 2))) if i < n / 2 else 0.0 for i in range(n)]
    hz = [0.0 if i < n / 2 else max(0.0, 800 * math.sin(math.pi * (i - n / 2) / (n / 2))) for i in range(n)]
    return {"time_s": t, "fore_grf_y_n": [0.1 * v for v in fz], "fore_grf_z_n": fz,
            "hind_grf_y_n": [-0.1 * v for v in hz], "hind_grf_z_n": hz,
            "fore_coffin_y_mm": [100.0 + 3 * i for i in range(n)],
            "fore_coffin_z_mm": [20.0 + 10 * math.sin(i / 5) for i in range(n)]}
for target in ("csv_trial", "json_trial"):
    os.makedirs(f"fuzz/corpus/{target}", exist_ok=True)
cols = trial()
names = list(cols)
rows = [",".join(names)] + [",".join(f"{cols[c][i]:.4f}" for c in names) for i in range(len(cols["time_s"]))]
open("fuzz/corpus/csv_trial/seed_valid.csv", "w").write("\n".join(rows) + "\n")
open("fuzz/corpus/csv_trial/seed_semicolon.csv", "w").write("# comment\n" + "\n".join(r.replace(",", ";") for r in rows) + "\r\n")
open("fuzz/corpus/csv_trial/seed_meta.csv", "w").write("side=right&condition=loaded&load_kg=12\n" + "\n".join(rows) + "\n")
json.dump({"metadata": {"side": "left", "condition": "loaded", "load_kg": 12}, "columns": cols},
          open("fuzz/corpus/json_trial/seed_valid.json", "w"))
for path in glob.glob("tests/fixtures/hostile/*"):
    if path.endswith("manifest.json") or os.path.getsize(path) > 65536:
        continue
    target = "json_trial" if path.endswith(".json") else "csv_trial"
    data = open(path, "rb").read()
    open(f"fuzz/corpus/{target}/hostile_{os.path.basename(path)}", "wb").write(data)
PY

for T in $TARGETS; do
  echo "== fuzzing $T for ${SECONDS_PER_TARGET}s (jobs=$JOBS)"
  mkdir -p "fuzz/artifacts/$T"
  LOG="fuzz/fuzz-$T.log"
  # -max_len 65536: a trial is larger, but the parsers' branches are all reachable in 64 KiB.
  set +e
  PAR=()
  [ "$JOBS" -gt 1 ] && PAR=(-jobs="$JOBS" -workers="$JOBS")
  (cd fuzz && "${FUZZ[@]}" run "$T" "corpus/$T" -- \
      -max_total_time="$SECONDS_PER_TARGET" -max_len=65536 "${PAR[@]}" \
      -timeout=10 -rss_limit_mb=2048 -print_final_stats=1) 2>&1 | tee "$LOG" | grep -E 'DONE|pulse|NEW_FUNC|crash|panicked|ERROR|stat::' | tail -n 40
  STATUS=${PIPESTATUS[0]}
  set -e
  echo "== $T exit status $STATUS; crashes: $(ls "fuzz/artifacts/$T" | wc -l) (fuzz/artifacts/$T)"
done
