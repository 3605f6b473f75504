#include "scenes/atomic_file.h"

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>
#include <system_error>

#include <unistd.h>

#include "scenes/error.h"

namespace occ {
namespace fs = std::filesystem;

namespace {
std::string unique_suffix() {
  static std::atomic<unsigned> counter{0};
  std::ostringstream s;
  s << ".tmp." << ::getpid() << "." << counter.fetch_add(1);
  return s.str();
}
}  // namespace

AtomicFile::AtomicFile(fs::path destination) : dest_(std::move(destination)) {
  std::error_code ec;
  fs::path parent = dest_.parent_path();
  if (!parent.empty()) {
    fs::create_directories(parent, ec);
    if (ec) throw Error(dest_.string(), "cannot create folder " + parent.string() + ": " + ec.message());
  }
  temp_ = dest_;
  temp_ += unique_suffix();
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    std::error_code ec;
    fs::remove(temp_, ec);
  }
}

void AtomicFile::commit() {
  std::error_code ec;
  if (!fs::exists(temp_, ec)) throw Error(dest_.string(), "nothing was written");
  fs::rename(temp_, dest_, ec);
  if (ec) throw Error(dest_.string(), "cannot rename temporary file into place: " + ec.message());
  committed_ = true;
}

void write_file_atomic(const fs::path& path, const void* data, size_t size) {
  AtomicFile file(path);
  {
    std::FILE* f = std::fopen(file.temp_path().c_str(), "wb");
    if (!f) throw Error(path.string(), std::string("cannot open for writing: ") + std::strerror(errno));
    size_t written = size ? std::fwrite(data, 1, size, f) : 0;
    bool ok = written == size;
    ok = (std::fclose(f) == 0) && ok;
    if (!ok) throw Error(path.string(), "write failed (disk full?)");
  }
  file.commit();
}

void write_text_atomic(const fs::path& path, std::string_view text) {
  write_file_atomic(path, text.data(), text.size());
}

std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path.string(), "cannot open for reading");
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad()) throw Error(path.string(), "read failed");
  return s.str();
}

}  // namespace occ
