# libFuzzer targets, one per parser (docs/ROBUSTNESS.md). With OCC_FUZZ (clang, its own build
# folder: scripts/fuzz.sh) each is a libFuzzer binary fuzz_<name>; in the normal build each is a
# replay test over its committed seeds and regression inputs (replay_main.cpp).
set(occ_fuzz_targets
  npy npz dataset_info forecast_manifest forecast_archive safetensors tokenizer_config qa
  token_cache world_model_config studio_messages)
set(occ_fuzz_dir ${CMAKE_CURRENT_SOURCE_DIR})

function(occ_fuzz_libs name)
  target_link_libraries(${name} PRIVATE occ_scenes occ_analysis occ_model_io occ_studio_protocol
                                        occ_warnings)
endfunction()

foreach(t ${occ_fuzz_targets})
  if(OCC_FUZZ)
    add_executable(fuzz_${t} fuzz_${t}.cpp)
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
    occ_fuzz_libs(fuzz_${t})
  else()
    add_executable(fuzz_${t}_replay fuzz_${t}.cpp replay_main.cpp)
    occ_fuzz_libs(fuzz_${t}_replay)
    set(inputs ${occ_fuzz_dir}/seeds/${t})
    if(EXISTS ${occ_fuzz_dir}/regressions/${t})
      list(APPEND inputs ${occ_fuzz_dir}/regressions/${t})
    endif()
    add_test(NAME fuzz_replay_${t} COMMAND fuzz_${t}_replay ${inputs})
    set_tests_properties(fuzz_replay_${t} PROPERTIES TIMEOUT 60 LABELS fuzz)
    if(OCC_SANITIZE)
      # As scripts/fuzz.sh's -malloc_limit_mb: one allocation over 256 MB from these inputs of a
      # few kB is a hostile size that got through (the fixed npz bug allocated 905 MB).
      set_tests_properties(fuzz_replay_${t} PROPERTIES ENVIRONMENT
        "ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:max_allocation_size_mb=256")
    endif()
  endif()
endforeach()

# The seed corpora's generator (scripts/fuzz.sh --seeds).
add_executable(fuzz_make_seeds make_seeds.cpp)
occ_fuzz_libs(fuzz_make_seeds)
