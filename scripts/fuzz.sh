#!/usr/bin/env bash
# Builds the libFuzzer targets (tests/fuzz, clang, ASan + UBSan) in build-fuzz/ and runs them.
#   scripts/fuzz.sh [TARGET...] [--seconds N] [--runs N] [--seeds] [--build-only]
# TARGET: npy npz dataset_info forecast_manifest forecast_archive safetensors tokenizer_config qa
# token_cache world_model_config (default: all, one after another). --seconds N: run each for N s (default 20);
# --runs N: stop each after N executions instead (whichever comes first). --seeds: regenerate the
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
targets=()
while [ $# -gt 0 ]; do
  case "$1" in
    --seconds) seconds=$2; shift 2 ;;
    --runs) runs=$2; shift 2 ;;
    --seeds) seeds=1; shift ;;
    --build-only) build_only=1; shift ;;
    -h|--help) sed -n 2,9p "$0"; exit 0 ;;
    -*) echo "fuzz.sh: unknown option $1" >&2; exit 2 ;;
    *) targets+=("$1"); shift ;;
  esac
done
all=(npy npz dataset_info forecast_manifest forecast_archive safetensors tokenizer_config qa token_cache
  world_model_config)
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

status=0
for t in "${targets[@]}"; do
  dict=tests/fuzz/dict/json.dict
  case "$t" in npy|npz|forecast_archive|token_cache) dict=tests/fuzz/dict/npy.dict ;; esac
  corpus=$build/corpus/$t
  artifacts=$build/artifacts/$t
  mkdir -p "$corpus" "$artifacts"
  log=$build/fuzz-$t.log
  # One process, no forking: a finding stops the run. Any single allocation over 256 MB from a
  # small input is a hostile size that got through (-malloc_limit_mb); 10 s per input is a hang.
  set +e
  "$build/bin/fuzz_$t" -max_total_time="$seconds" -runs="$runs" -dict="$dict" \
    -timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=256 -print_final_stats=1 \
    -artifact_prefix="$artifacts/" "$corpus" "tests/fuzz/seeds/$t" >"$log" 2>&1
  rc=$?
  set -e
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rate=$(grep -o 'exec/s: [0-9]*' "$log" | tail -1 | cut -d' ' -f2)
  if [ $rc -ne 0 ]; then
    echo "fuzz $t: FINDING after ${execs:-?} executions (log $log, input in $artifacts/)"
    grep -m3 -E "ERROR|SUMMARY|violated|terminate" "$log" || tail -5 "$log"
    status=1
  else
    echo "fuzz $t: ${execs:-?} executions, ${rate:-?} exec/s, no finding"
  fi
done
exit $status
