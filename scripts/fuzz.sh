#!/usr/bin/env bash
# Builds the libFuzzer targets (tests/fuzz, clang, ASan + UBSan) in build-fuzz/ and runs them.
#   scripts/fuzz.sh [TARGET...] [--seconds N] [--runs N] [--jobs N] [--seeds] [--build-only]
# TARGET: npy npz dataset_info forecast_manifest forecast_archive safetensors tokenizer_config qa
# token_cache world_model_config (default: all). --seconds N: run each for N s (default 20);
# --runs N: stop each after N executions instead (whichever comes first); --jobs N: run N targets
# at a time (default 1; OCC_FUZZ_JOBS). --seeds: regenerate the
# committed seed corpora (tests/fuzz/seeds) and exit. Each run starts from the seeds and the
# inputs earlier runs found (build-fuzz/corpus/<target>); a finding is written to
# build-fuzz/artifacts/<target>/ and makes the script fail. The summary lines give executions.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
seconds=20
runs=-1
seeds=0
build_only=0
fuzz_jobs=${OCC_FUZZ_JOBS:-1}
targets=()
while [ $# -gt 0 ]; do
  case "$1" in
    --seconds) seconds=$2; shift 2 ;;
    --runs) runs=$2; shift 2 ;;
    --jobs) fuzz_jobs=$2; shift 2 ;;
    --seeds) seeds=1; shift ;;
    --build-only) build_only=1; shift ;;
    -h|--help) sed -n 2,10p "$0"; exit 0 ;;
    -*) echo "fuzz.sh: unknown option $1" >&2; exit 2 ;;
    *) targets+=("$1"); shift ;;
  esac
done
all=(npy npz dataset_info forecast_manifest forecast_archive safetensors tokenizer_config qa token_cache
  world_model_config studio_messages)
[ ${#targets[@]} -eq 0 ] && targets=("${all[@]}")

build=build-fuzz
jobs=${OCC_JOBS:-$(nproc)}
if [ ! -f $build/CMakeCache.txt ]; then
  CC=clang CXX=clang++ cmake -S . -B $build -DCMAKE_BUILD_TYPE=Release -DOCC_FUZZ=ON >/dev/null
fi
if [ $seeds -eq 1 ]; then
  cmake --build $build -j"$jobs" --target fuzz_make_seeds
  rm -rf tests/fuzz/seeds
  ASAN_OPTIONS=detect_leaks=0 $build/bin/fuzz_make_seeds tests/fuzz/seeds
  du -sh tests/fuzz/seeds
  exit 0
fi
cmake --build $build -j"$jobs" --target "${targets[@]/#/fuzz_}"
[ $build_only -eq 1 ] && exit 0

# One target: its log in build-fuzz/fuzz-<target>.log, its summary line in .result.
run_target() {
  local t=$1 dict=tests/fuzz/dict/json.dict
  case "$t" in npy|npz|forecast_archive|token_cache) dict=tests/fuzz/dict/npy.dict ;; esac
  local corpus=$build/corpus/$t artifacts=$build/artifacts/$t log=$build/fuzz-$t.log rc execs rate
  mkdir -p "$corpus" "$artifacts"
  # One process, no forking: a finding stops the run. Any single allocation over 256 MB from a
  # small input is a hostile size that got through (-malloc_limit_mb); 10 s per input is a hang.
  set +e
  "$build/bin/fuzz_$t" -max_total_time="$seconds" -runs="$runs" -dict="$dict" \
    -timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=256 -print_final_stats=1 \
    -artifact_prefix="$artifacts/" "$corpus" "tests/fuzz/seeds/$t" >"$log" 2>&1
  rc=$?
  set -e
  # A crash log may have neither line (pipefail would end the function here without a result).
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1) || true
  rate=$( (grep -o 'exec/s: [0-9]*' "$log" || true) | tail -1 | cut -d' ' -f2)
  if [ $rc -ne 0 ]; then
    { echo "fuzz $t: FINDING after ${execs:-?} executions (log $log, input in $artifacts/)"
      grep -m3 -E "ERROR|SUMMARY|violated|terminate" "$log" || tail -5 "$log"; } >"$log.result"
    return 1
  fi
  echo "fuzz $t: ${execs:-?} executions, ${rate:-?} exec/s, no finding" >"$log.result"
}

for t in "${targets[@]}"; do
  rm -f "$build/fuzz-$t.log.result"
  while [ "$(jobs -rp | wc -l)" -ge "$fuzz_jobs" ]; do wait -n || true; done
  run_target "$t" &
done
wait || true
status=0
for t in "${targets[@]}"; do
  result=$build/fuzz-$t.log.result
  if [ -f "$result" ]; then cat "$result"; else echo "fuzz $t: no result (log $build/fuzz-$t.log)"; fi
  grep -q "no finding" "$result" 2>/dev/null || status=1
done
exit $status
