# The `occ` executable: main.cpp plus one cmd_<name>.cpp per subcommand.
file(GLOB occ_command_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
add_executable(occ main.cpp progress.cpp ${occ_command_sources})
target_link_libraries(occ PRIVATE occ_scenes CLI11::CLI11 occ_warnings)
# Later layers link in when they exist.
foreach(lib occ_analysis occ_render occ_exports occ_model)
  if(TARGET ${lib})
    target_link_libraries(occ PRIVATE ${lib})
  endif()
endforeach()
# jemalloc (retain, no decay) for libtorch's big tensors: model/malloc_conf.cpp's malloc_conf
# symbol must be linked into the executable itself, hence an object library linked directly.
if(TARGET occ_malloc)
  target_link_libraries(occ PRIVATE occ_malloc)
endif()
