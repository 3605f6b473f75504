#include "exports/assimp_memory_io.h"

#include <algorithm>
#include <cstring>
#include <string_view>

namespace occ::detail {
namespace {

// A growable byte buffer with a cursor. Its bytes land in the file map when it is destroyed:
// some exporters (glTF) delete their streams directly instead of calling IOSystem::Close().
class MemoryStream : public Assimp::IOStream {
 public:
  MemoryStream(std::map<std::string, std::string>& files, std::string path, std::string initial)
      : files_(files), path_(std::move(path)), data_(std::move(initial)) {}
  ~MemoryStream() override { files_[path_] = std::move(data_); }

  size_t Read(void* buffer, size_t size, size_t count) override {
    if (size == 0) return 0;
    size_t available = (data_.size() - std::min(pos_, data_.size())) / size;
    size_t n = std::min(count, available);
    std::memcpy(buffer, data_.data() + pos_, n * size);
    pos_ += n * size;
    return n;
  }
  size_t Write(const void* buffer, size_t size, size_t count) override {
    size_t bytes = size * count;
    if (pos_ + bytes > data_.size()) data_.resize(pos_ + bytes);
    std::memcpy(data_.data() + pos_, buffer, bytes);
    pos_ += bytes;
    return count;
  }
  aiReturn Seek(size_t offset, aiOrigin origin) override {
    // Like a file, the cursor may move past the end (the GLB writer skips its header, writes the
    // chunks and comes back); a later write fills the gap with zeros.
    size_t base = origin == aiOrigin_SET ? 0 : origin == aiOrigin_CUR ? pos_ : data_.size();
    pos_ = base + offset;
    return aiReturn_SUCCESS;
  }
  size_t Tell() const override { return pos_; }
  size_t FileSize() const override { return data_.size(); }
  void Flush() override {}

 private:
  std::map<std::string, std::string>& files_;
  std::string path_;
  std::string data_;
  size_t pos_ = 0;
};

}  // namespace

bool MemoryIOSystem::Exists(const char* path) const {
  return files_.count(path) > 0;
}

Assimp::IOStream* MemoryIOSystem::Open(const char* path, const char* mode) {
  std::string_view m(mode ? mode : "rb");
  bool writing = m.find('w') != std::string_view::npos;
  auto it = files_.find(path);
  if (!writing && it == files_.end()) return nullptr;  // exporters only read back what they wrote
  return new MemoryStream(files_, path, writing ? std::string() : it->second);
}

void MemoryIOSystem::Close(Assimp::IOStream* stream) {
  delete stream;
}

}  // namespace occ::detail
