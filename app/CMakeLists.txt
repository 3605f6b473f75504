# The `occ` executable: main.cpp plus one cmd_<name>.cpp per subcommand. The model commands
# (train, tokenize, reconstruct) are a plugin, occ-model-commands.so next to the executable:
# libtorch's static initialisers take ~0.8 s, which every other command would pay at start-up.
file(GLOB occ_command_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
add_executable(occ main.cpp progress.cpp view_options.cpp model_commands_launcher.cpp ${occ_command_sources})
target_link_libraries(occ PRIVATE occ_scenes CLI11::CLI11 occ_warnings ${CMAKE_DL_LIBS})
# occ train text-tokenizer: its own executable, run by the launcher, because SentencePiece's
# protobuf-lite and libtorch's protobuf cannot share a process (language/CMakeLists.txt).
add_executable(occ_text_tokenizer_exe text_tokenizer_main.cpp)
set_target_properties(occ_text_tokenizer_exe PROPERTIES OUTPUT_NAME occ-text-tokenizer)
target_link_libraries(occ_text_tokenizer_exe PRIVATE occ_text_tokenizer occ_analysis CLI11::CLI11 occ_warnings)
add_dependencies(occ occ_text_tokenizer_exe)
# Later layers link in when they exist.
foreach(lib occ_analysis occ_language occ_render occ_exports occ_views occ_studio)
  if(TARGET ${lib})
    target_link_libraries(occ PRIVATE ${lib})
  endif()
endforeach()

if(TARGET occ_model)
  add_library(occ_model_commands MODULE model_commands/plugin.cpp model_commands/cmd_train.cpp model_commands/train_console.cpp model_commands/cmd_train_thresholds.cpp
              model_commands/cmd_tokenize.cpp model_commands/cmd_reconstruct.cpp model_commands/cmd_model_forecast.cpp model_commands/cmd_llama.cpp
              model_commands/cmd_train_world_model.cpp model_commands/world_model_run.cpp model_commands/cmd_answer.cpp progress.cpp)
  target_link_libraries(occ_model_commands PRIVATE occ_model occ_analysis occ_scenes CLI11::CLI11 occ_warnings)
  set_target_properties(occ_model_commands PROPERTIES PREFIX "" OUTPUT_NAME occ-model-commands
                        LIBRARY_OUTPUT_DIRECTORY ${CMAKE_RUNTIME_OUTPUT_DIRECTORY})
  # Building occ builds the plugin, so `occ tokenize` works after any build of occ.
  add_dependencies(occ occ_model_commands)
  target_link_libraries(occ PRIVATE occ_thread_environment)
  target_compile_definitions(occ PRIVATE OCC_WITH_THREAD_ENVIRONMENT=1)
endif()
# jemalloc (retain, no decay) for libtorch's big tensors: model/malloc_conf.cpp's malloc_conf
# symbol must be in the executable itself (the allocator is chosen before the plugin loads).
if(TARGET occ_malloc)
  target_link_libraries(occ PRIVATE occ_malloc)
endif()
