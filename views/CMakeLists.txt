# The view layer shared by occ render / figure / video / export-mesh and the studio: one frame
# reference syntax, what a panel shows for a sample (grids, paths, scores, captions), the ego-path
# overlays, the video step planner and frame pipeline, and make_video(). Sits above render,
# analysis and exports, below app.
add_library(occ_views STATIC
  camera_choice.cpp
  figure_job.cpp
  frame_mesh.cpp
  frame_render.cpp
  frame_ref.cpp
  panel.cpp
  panel_text.cpp
  path_overlay.cpp
  step_planner.cpp
  video.cpp
  video_pipeline.cpp
)
target_include_directories(occ_views PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(occ_views
  PUBLIC occ_render occ_analysis occ_exports occ_scenes Eigen3::Eigen Threads::Threads
  PRIVATE occ_warnings)
