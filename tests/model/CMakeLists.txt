# Model tests. Torch TUs are slow to compile (~20 s each), so there are few of them.
# The file formats' test needs no torch (occ_model_io), so the sanitizer build runs it too.
occ_add_test(model_io_test SOURCES model_io_test.cpp LIBS occ_model_io)
if(TARGET occ_model)
  occ_add_test(world_model_config_test SOURCES world_model_config_test.cpp LIBS occ_model occ_malloc)
  occ_add_test(world_model_test SOURCES world_model_test.cpp LIBS occ_model occ_malloc TIMEOUT 300)
  # It also runs `occ llama logits` as a user would.
  if(TARGET occ)
    add_dependencies(world_model_test occ)
  endif()
  occ_add_test(model_tokenizer_test SOURCES model_tokenizer_test.cpp LIBS occ_model occ_malloc TIMEOUT 240)
  occ_add_test(model_tokenizer_slow_test SOURCES model_tokenizer_slow_test.cpp LIBS occ_model occ_malloc
               LABEL slow TIMEOUT 400)
endif()
# No torch: the launcher's thread-pool settings, through a helper process it runs.
add_executable(thread_env_probe thread_env_probe.cpp)
target_link_libraries(thread_env_probe PRIVATE occ_thread_environment occ_warnings)
occ_add_test(thread_environment_test SOURCES thread_environment_test.cpp)
target_compile_definitions(thread_environment_test PRIVATE
  THREAD_ENV_PROBE="$<TARGET_FILE:thread_env_probe>")
add_dependencies(thread_environment_test thread_env_probe)
# The token-shift baseline's grid motion (no torch in the test itself).
if(TARGET occ_model)
  occ_add_test(model_token_shift_test SOURCES token_shift_test.cpp LIBS occ_model occ_malloc)
  # The world model's training sequences (no torch) and its trainer (stages 2 and 3, resume, LoRA).
  occ_add_test(model_world_model_data_test SOURCES world_model_data_test.cpp LIBS occ_model occ_malloc)
  occ_add_test(model_world_model_train_test SOURCES world_model_train_test.cpp LIBS occ_model occ_malloc TIMEOUT 240)
endif()
