#include "scenes/json_limits.h"

#include <algorithm>

#include "scenes/atomic_file.h"
#include "scenes/error.h"

namespace occ {

void check_json_limits(std::string_view text, const std::string& where) {
  if (text.size() > kMaxJsonFileBytes)
    throw Error(where, "JSON text of " + std::to_string(text.size()) + " bytes is over the " +
                           std::to_string(kMaxJsonFileBytes >> 20) + " MiB limit for JSON input");
  int depth = 0;
  size_t i = 0;
  const size_t n = text.size();
  while (i < n) {
    const char c = text[i];
    if (c == '"') {
      // A string: skip to its closing quote, over escapes; its length is the limit's measure.
      const size_t start = ++i;
      while (i < n && text[i] != '"') i += text[i] == '\\' ? 2 : 1;
      if (std::min(i, n) - start > kMaxJsonStringBytes)
        throw Error(where, "a JSON string of " + std::to_string(std::min(i, n) - start) +
                               " bytes is over the " + std::to_string(kMaxJsonStringBytes >> 20) +
                               " MiB limit for one string");
      ++i;
    } else if (c == '[' || c == '{') {
      if (++depth > kMaxJsonDepth)
        throw Error(where, "JSON nesting is deeper than the limit of " +
                               std::to_string(kMaxJsonDepth) + " levels");
      ++i;
    } else {
      if ((c == ']' || c == '}') && depth > 0) --depth;
      ++i;
    }
  }
}

std::string read_json_file(const std::filesystem::path& path) {
  std::string text = read_file(path, kMaxJsonFileBytes, "JSON files");
  check_json_limits(text, path.string());
  return text;
}

}  // namespace occ
