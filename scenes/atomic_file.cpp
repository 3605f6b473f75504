#include "scenes/atomic_file.h"

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <random>
#include <sstream>
#include <system_error>

#include <sys/stat.h>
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
    if (ec)
      throw Error(dest_.string(), "cannot create folder " + parent.string() + ": " + ec.message());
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
    if (!f)
      throw Error(path.string(), std::string("cannot open for writing: ") + std::strerror(errno));
    // The error says why (ENOSPC "No space left on device", EFBIG, EIO): the first failure's
    // errno, from the write or from the flush in fclose.
    int err = 0;
    errno = 0;
    const size_t written = size ? std::fwrite(data, 1, size, f) : 0;
    if (written != size) err = errno ? errno : EIO;
    if (std::fclose(f) != 0 && err == 0) err = errno ? errno : EIO;
    if (err != 0) throw Error(path.string(), std::string("write failed: ") + std::strerror(err));
  }
  file.commit();
}

void write_text_atomic(const fs::path& path, std::string_view text) {
  write_file_atomic(path, text.data(), text.size());
}

std::string read_file(const fs::path& path) {
  return read_file(path, UINT64_MAX, "");
}

std::string read_file(const fs::path& path, uint64_t max_bytes, std::string_view what) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw Error(path.string(), "cannot open for reading");
  struct Closer {
    std::FILE* f;
    ~Closer() { std::fclose(f); }
  } closer{f};
  // The size comes first, so that an oversized file is refused before anything is allocated.
  struct stat st {};
  if (::fstat(::fileno(f), &st) != 0) throw Error(path.string(), "cannot stat for reading");
  if (S_ISDIR(st.st_mode)) throw Error(path.string(), "is a folder, not a file");
  const uint64_t size = S_ISREG(st.st_mode) ? uint64_t(st.st_size) : 0;
  auto refuse_over_limit = [&](uint64_t bytes) {
    throw Error(path.string(), "file of " + std::to_string(bytes) + " bytes is over the " +
                                   std::to_string(max_bytes) + "-byte limit for " +
                                   std::string(what));
  };
  if (size > max_bytes) refuse_over_limit(size);
  std::string out(size_t(size), '\0');
  size_t got = size ? std::fread(out.data(), 1, out.size(), f) : 0;
  out.resize(got);
  // Pipes and /proc files report no size, and a file may grow while it is read: read the rest.
  char chunk[65536];
  size_t n;
  while ((n = std::fread(chunk, 1, sizeof chunk, f)) > 0) {
    if (out.size() + n > max_bytes) refuse_over_limit(out.size() + n);
    out.append(chunk, n);
  }
  if (std::ferror(f))
    throw Error(path.string(), std::string("read failed: ") + std::strerror(errno));
  return out;
}

}  // namespace occ
