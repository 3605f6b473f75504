#!/usr/bin/env bash
# The test command of the README: installs what is missing, builds, runs the whole suite.
#   scripts/test.sh [CTEST ARGS...]    Release build in build/, every test
#   scripts/test.sh --sanitize [...]   AddressSanitizer + UndefinedBehaviorSanitizer build of the
#                                      torch-free libraries and their tests in build-sanitize/
#                                      (docs/ROBUSTNESS.md); any report fails the test
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=${OCC_JOBS:-$(nproc)}
if [ "${1:-}" != "--sanitize" ]; then
  bash scripts/install-deps.sh
  bash scripts/build.sh
  cd build
  exec ctest -j"$jobs" --output-on-failure --timeout 900 "$@"
fi
shift
bash scripts/install-deps.sh
# The parsers, metrics, generator and file formats: everything a user's files reach without
# libtorch (whose own build is not instrumented) and without the GPU-less GL/ray-tracing stacks.
targets=(test_scenes_io test_scenes_gen test_analysis_occupancy test_analysis_planning
  test_analysis_forecast_io test_analysis_qa test_analysis_baselines model_io_test test_limits
  fuzz_npy_replay fuzz_npz_replay fuzz_dataset_info_replay fuzz_forecast_manifest_replay
  fuzz_forecast_archive_replay fuzz_safetensors_replay fuzz_tokenizer_config_replay
  fuzz_qa_replay fuzz_token_cache_replay fuzz_world_model_config_replay)
cmake -S . -B build-sanitize -DCMAKE_BUILD_TYPE=RelWithDebInfo -DOCC_SANITIZE=ON \
  -DOCC_WITH_TORCH=OFF -DOCC_BUILD_BENCH=OFF >/dev/null
cmake --build build-sanitize -j"$jobs" --target "${targets[@]}"
cd build-sanitize
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
# Only the targets built above (ctest lists the others as <target>_NOT_BUILT).
exec ctest -j"$jobs" --output-on-failure --timeout 900 -E "_NOT_BUILT" "$@"
