# Scenes: data types, Occ3D IO, dataset info files, and (python-labelled) numpy interop.
occ_add_test(test_scenes_io
  SOURCES test_npy.cpp test_occ3d_io.cpp test_dataset_json.cpp
  LIBS occ_scenes TIMEOUT 60)
# Needs Debian's python3-numpy; skips itself when /usr/bin/python3 or numpy is absent.
occ_add_test(test_scenes_numpy
  SOURCES test_numpy_interop.cpp
  LIBS occ_scenes LABEL python TIMEOUT 120)
# `occ info`, compiled from app/cmd_info.cpp and driven through CLI11 like main() does.
if(TARGET CLI11::CLI11)
  occ_add_test(test_scenes_info
    SOURCES test_cmd_info.cpp ${PROJECT_SOURCE_DIR}/app/cmd_info.cpp
    LIBS occ_scenes occ_analysis CLI11::CLI11 TIMEOUT 60)
  # Real nuScenes infos (issue 14): a pickle written by python3-numpy, the converter, occ info.
  occ_add_test(test_scenes_real_infos
    SOURCES test_real_infos.cpp ${PROJECT_SOURCE_DIR}/app/cmd_info.cpp
    LIBS occ_scenes occ_analysis CLI11::CLI11 LABEL python TIMEOUT 120)
endif()
