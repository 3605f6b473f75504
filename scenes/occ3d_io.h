// Occ3D frames (labels.npz with semantics, mask_lidar, mask_camera) and datasets on disk:
// gts/<scene>/<token>/labels.npz plus one JSON info file (schema in docs/DATA.md).
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "scenes/grid.h"
#include "scenes/scene.h"

namespace occ {

// Reads an Occ3D labels.npz. Masks missing from the file stay empty; semantics is required.
// Errors name the file: not a zip, truncated, missing member, wrong dtype or shape, label > 17.
OccupancyGrid read_labels_npz(const std::filesystem::path& path,
                              const GridSpec& spec = GridSpec::occ3d());
// The same from an archive in memory; `where` names it in errors.
OccupancyGrid parse_labels_npz(const void* bytes, size_t size, const std::string& where,
                               const GridSpec& spec = GridSpec::occ3d());
// Writes semantics (and the masks that are present) as numpy.savez_compressed would; atomic.
void write_labels_npz(const std::filesystem::path& path, const OccupancyGrid& grid);

// File name of the dataset's info JSON inside its root.
constexpr const char* kDatasetInfoFile = "occ_infos.json";

// Reads root/occ_infos.json and checks it (NaN poses, missing frames on disk, ...).
Dataset read_dataset(const std::filesystem::path& root);
// Parses and checks the text of an info file (`file` names it in errors), without looking at
// the disk: the frames' labels.npz are not checked and the dataset's root is left empty.
Dataset parse_dataset_info(std::string_view text, const std::string& file);
// Writes root/occ_infos.json atomically (frames' labels.npz are written separately).
void write_dataset_info(const Dataset& dataset, const std::filesystem::path& root);
// root/gts/<scene>/<token>/labels.npz
std::filesystem::path frame_labels_path(const std::filesystem::path& root, const Scene& scene,
                                        const Frame& frame);

}  // namespace occ
