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
# libtorch and without the GL/ray-tracing stacks. libtorch is Debian's uninstrumented build (an
# instrumented one means building torch itself, hours): ASan would see none of its memory use, so
# the model's tests (and `occ`, which loads the model plugin) stay in the normal build; the model's
# file formats (occ_model_io) are torch-free and are here. docs/ROBUSTNESS.md, "Sanitizers".
# OCC_SANITIZE_TARGETS="t1 t2 ..." builds and runs a subset.
targets=(test_scenes_io test_scenes_numpy test_scenes_info test_scenes_gen
  test_analysis_occupancy test_analysis_planning test_analysis_forecast_io test_analysis_qa
  test_analysis_baselines test_analysis_realism test_language_actions test_language_qa_program
  test_language_qa_generate model_io_test test_limits
  fuzz_npy_replay fuzz_npz_replay fuzz_dataset_info_replay fuzz_forecast_manifest_replay
  fuzz_forecast_archive_replay fuzz_safetensors_replay fuzz_tokenizer_config_replay
  fuzz_qa_replay fuzz_token_cache_replay fuzz_world_model_config_replay fuzz_studio_messages_replay)
if [ -n "${OCC_SANITIZE_TARGETS:-}" ]; then read -r -a targets <<<"$OCC_SANITIZE_TARGETS"; fi
cmake -S . -B build-sanitize -DCMAKE_BUILD_TYPE=RelWithDebInfo -DOCC_SANITIZE=ON \
  -DOCC_WITH_TORCH=OFF -DOCC_BUILD_BENCH=OFF >/dev/null
cmake --build build-sanitize -j"$jobs" --target "${targets[@]}"
cd build-sanitize
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
# Only the tests of the targets built above: gtest suites that were not built are listed as
# <target>_NOT_BUILT; a replay test whose target is not in the list is left out by name.
skip="_NOT_BUILT|^studio_e2e_chromium\$"
for t in npy npz dataset_info forecast_manifest forecast_archive safetensors tokenizer_config qa \
  token_cache world_model_config studio_messages; do
  [[ " ${targets[*]} " == *" fuzz_${t}_replay "* ]] || skip="$skip|^fuzz_replay_${t}\$"
done
exec ctest -j"$jobs" --output-on-failure --timeout 900 -E "$skip" "$@"
