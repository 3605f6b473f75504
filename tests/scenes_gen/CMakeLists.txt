# World generator: determinism, physical plausibility, masks, commands and statuses.
# gen_preview is a developer tool (PNG previews of a scene), not a test.
add_executable(gen_preview gen_preview.cpp)
target_link_libraries(gen_preview PRIVATE occ_scenes occ_warnings)
occ_add_test(test_scenes_gen SOURCES test_generator.cpp LIBS occ_scenes occ_analysis TIMEOUT 180)
