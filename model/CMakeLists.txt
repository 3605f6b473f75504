# occ_model: the scene tokenizer and the generative world model in libtorch. Torch stays inside this
# folder: public headers expose plain C++ types only; model/internal/ headers are private.

# The model's file formats without torch (safetensors, token grids and caches, tokenizer and
# world-model configs): tools, the fuzz targets and the sanitizer build use them without libtorch.
add_library(occ_model_io STATIC
  safetensors.cpp
  token_io.cpp
  tokenizer_config.cpp
  world_model_config.cpp
)
target_include_directories(occ_model_io PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(occ_model_io PRIVATE OCC_MODEL_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(occ_model_io PUBLIC occ_scenes PRIVATE occ_warnings)
# Thread-pool settings for OpenMP and OpenBLAS (model/thread_environment.h), without torch: the
# `occ` launcher applies them before it loads the model-commands plugin.
add_library(occ_thread_environment STATIC thread_environment.cpp)
target_include_directories(occ_thread_environment PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(occ_thread_environment PRIVATE occ_warnings)

if(NOT OCC_WITH_TORCH)
  return()
endif()

find_package(Torch REQUIRED PATHS /usr/lib/x86_64-linux-gnu/cmake/Torch)

# jemalloc with retain + no decay: glibc returns big tensors' pages to the OS and re-faults them
# at ~2.5 ms/MB (MEASURED.md), which makes training 4-6x slower. Executables that run the model
# link this object library directly (its malloc_conf symbol must end up in the executable).
add_library(occ_malloc OBJECT malloc_conf.cpp)
target_link_libraries(occ_malloc INTERFACE /usr/lib/x86_64-linux-gnu/libjemalloc.so)


add_library(occ_model STATIC
  llama_net.cpp
  radix_order.cpp
  sampler.cpp
  spatial_attention.cpp
  token_sequence.cpp
  token_shift.cpp
  tokenizer.cpp
  tokenizer_net.cpp
  train_tokenizer.cpp
  train_world_model.cpp
  training_loop.cpp
  world_model.cpp
  world_model_data.cpp
  world_model_forecast.cpp
)
target_include_directories(occ_model PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(occ_model PRIVATE OCC_MODEL_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(occ_model PUBLIC occ_model_io occ_scenes PRIVATE ${TORCH_LIBRARIES} Threads::Threads occ_warnings)
if(TARGET occ_analysis)
  target_link_libraries(occ_model PUBLIC occ_analysis)
endif()
# The world model's sequences use the unified vocabulary, action bins and text tokenizer.
if(TARGET occ_language)
  target_link_libraries(occ_model PUBLIC occ_language)
endif()
# Torch headers in the private sources and the tests that include model/internal/.
target_include_directories(occ_model SYSTEM PUBLIC ${TORCH_INCLUDE_DIRS})
