// Writes that never leave a half-written file behind: data goes to a temporary sibling and is
// renamed over the destination only when complete. If the writer is destroyed before commit()
// (an exception, an interrupted export), the temporary is removed and the destination untouched.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace occ {

class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path destination);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  // Path to write to (in the destination's folder, so the rename is atomic). Parent folders
  // are created on construction.
  const std::filesystem::path& temp_path() const { return temp_; }
  const std::filesystem::path& destination() const { return dest_; }

  // Renames the temporary over the destination; throws occ::Error naming the destination.
  void commit();

 private:
  std::filesystem::path dest_;
  std::filesystem::path temp_;
  bool committed_ = false;
};

// Whole-buffer conveniences built on AtomicFile.
void write_file_atomic(const std::filesystem::path& path, const void* data, size_t size);
void write_text_atomic(const std::filesystem::path& path, std::string_view text);

// Reads a whole file; throws occ::Error naming the file when it cannot be read.
std::string read_file(const std::filesystem::path& path);
// The same, refusing (before reading) a file larger than `max_bytes`: the error names the limit
// and `what` it is for ("JSON files", ...).
std::string read_file(const std::filesystem::path& path, uint64_t max_bytes, std::string_view what);

}  // namespace occ
