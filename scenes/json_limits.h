// Limits on JSON input, checked on the raw text before a JSON library parses it: a hostile file
// (a multi-gigabyte string, nesting deep enough to overflow the stack of a recursive copy or
// dump) is refused with an occ::Error that names the limit, before any large allocation.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace occ {

// The largest JSON file read: a nuScenes-sized occ_infos.json is about 230 MB (docs/DATA.md).
constexpr uint64_t kMaxJsonFileBytes = uint64_t(1) << 30;  // 1 GiB
// Deepest nesting of arrays and objects; our formats use at most 10 levels.
constexpr int kMaxJsonDepth = 128;
// Longest string value or key (tokens, names, notes, questions are all far shorter).
constexpr size_t kMaxJsonStringBytes = size_t(16) << 20;  // 16 MiB

// Throws occ::Error(where, ...) when `text` is over a limit above. Linear, allocation-free; it
// does not validate the JSON otherwise.
void check_json_limits(std::string_view text, const std::string& where);

// Reads a JSON file: refuses a file over kMaxJsonFileBytes before reading it, then checks the
// text with check_json_limits. Errors name the file.
std::string read_json_file(const std::filesystem::path& path);

}  // namespace occ
