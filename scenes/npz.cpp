// .npz archives: a zip of "<name>.npy" members (numpy.savez stores, savez_compressed deflates).
// libzip does the zip work; the handles live in small RAII wrappers.
#include <cstring>
#include <memory>

#include <zip.h>

#include "scenes/atomic_file.h"
#include "scenes/error.h"
#include "scenes/npy.h"

namespace occ {
namespace {

struct ArchiveCloser {
  void operator()(zip_t* z) const { zip_discard(z); }  // discard: never a partial write
};
using Archive = std::unique_ptr<zip_t, ArchiveCloser>;

struct MemberCloser {
  void operator()(zip_file_t* f) const { zip_fclose(f); }
};
using Member = std::unique_ptr<zip_file_t, MemberCloser>;

std::string zip_error_text(int code) {
  zip_error_t e;
  zip_error_init_with_code(&e, code);
  std::string s = zip_error_strerror(&e);
  zip_error_fini(&e);
  return s;
}

std::string archive_error(zip_t* z) { return zip_error_strerror(zip_get_error(z)); }

// Looks at the first bytes to tell "not a zip at all" from "a damaged zip".
bool starts_like_zip(const std::filesystem::path& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return false;
  char head[4] = {};
  size_t n = std::fread(head, 1, 4, f);
  std::fclose(f);
  return n == 4 && std::memcmp(head, "PK\x03\x04", 4) == 0;
}

bool ends_with(const std::string& s, const char* suffix) {
  size_t n = std::strlen(suffix);
  return s.size() >= n && s.compare(s.size() - n, n, suffix) == 0;
}

// DOS date of 1980-01-01 00:00: archives do not depend on when (or in which time zone) they
// were written, so the same arrays always give the same bytes.
constexpr zip_uint16_t kDosDate = (0 << 9) | (1 << 5) | 1;
constexpr zip_uint16_t kDosTime = 0;
// zlib's default level, which numpy's zipfile uses for savez_compressed.
constexpr zip_uint32_t kDeflateLevel = 6;

}  // namespace

std::map<std::string, NpyArray> read_npz(const std::filesystem::path& path) {
  const std::string where = path.string();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw Error(where, "file does not exist");
  int code = 0;
  Archive za(zip_open(path.c_str(), ZIP_RDONLY, &code));
  if (!za) {
    if (code == ZIP_ER_NOZIP && !starts_like_zip(path))
      throw Error(where, "not a zip archive (an .npz must be a zip of .npy members)");
    throw Error(where, "damaged or truncated zip archive: " + zip_error_text(code));
  }
  std::map<std::string, NpyArray> out;
  zip_int64_t n = zip_get_num_entries(za.get(), 0);
  std::vector<uint8_t> buffer;
  for (zip_int64_t i = 0; i < n; ++i) {
    zip_stat_t st;
    zip_stat_init(&st);
    if (zip_stat_index(za.get(), zip_uint64_t(i), 0, &st) != 0)
      throw Error(where, "cannot read zip entry " + std::to_string(i) + ": " + archive_error(za.get()));
    std::string name = st.name ? st.name : "";
    // numpy.load parses only .npy members; others are not arrays.
    if (!ends_with(name, ".npy")) continue;
    const std::string member_where = where + " (member " + name + ")";
    if (!(st.valid & ZIP_STAT_SIZE)) throw Error(member_where, "zip entry has no size");
    Member f(zip_fopen_index(za.get(), zip_uint64_t(i), 0));
    if (!f) throw Error(member_where, "cannot open: " + archive_error(za.get()));
    buffer.resize(size_t(st.size));
    zip_int64_t got = st.size ? zip_fread(f.get(), buffer.data(), st.size) : 0;
    if (got < 0)
      throw Error(member_where, std::string("damaged or truncated: ") +
                                    zip_error_strerror(zip_file_get_error(f.get())));
    if (zip_uint64_t(got) != st.size)
      throw Error(member_where, "truncated: read " + std::to_string(got) + " of " +
                                    std::to_string(st.size) + " bytes");
    out[name.substr(0, name.size() - 4)] = parse_npy(buffer.data(), buffer.size(), member_where);
  }
  return out;
}

void write_npz(const std::filesystem::path& path, const std::map<std::string, NpyArray>& members,
               bool compress) {
  const std::string where = path.string();
  // Serialise first: libzip reads the buffers only when the archive is closed.
  std::vector<std::vector<uint8_t>> images;
  images.reserve(members.size());
  for (const auto& [name, array] : members) {
    if (name.empty()) throw Error(where, "npz member with an empty name");
    images.push_back(serialize_npy(array));
  }

  if (members.empty()) {
    // An empty zip is only its end-of-central-directory record; libzip would write no file.
    static const uint8_t kEmptyZip[22] = {'P', 'K', 5, 6};
    write_file_atomic(path, kEmptyZip, sizeof kEmptyZip);
    return;
  }
  AtomicFile file(path);
  int code = 0;
  Archive za(zip_open(file.temp_path().c_str(), ZIP_CREATE | ZIP_TRUNCATE, &code));
  if (!za) throw Error(where, "cannot create zip archive: " + zip_error_text(code));
  size_t k = 0;
  for (const auto& [name, array] : members) {
    const auto& image = images[k++];
    zip_source_t* src = zip_source_buffer(za.get(), image.data(), image.size(), 0);
    if (!src) throw Error(where, "cannot add member " + name + ": " + archive_error(za.get()));
    zip_int64_t idx = zip_file_add(za.get(), (name + ".npy").c_str(), src, ZIP_FL_ENC_UTF_8);
    if (idx < 0) {
      zip_source_free(src);
      throw Error(where, "cannot add member " + name + ": " + archive_error(za.get()));
    }
    auto ui = zip_uint64_t(idx);
    if (zip_set_file_compression(za.get(), ui, compress ? ZIP_CM_DEFLATE : ZIP_CM_STORE,
                                 compress ? kDeflateLevel : 0) != 0 ||
        zip_file_set_dostime(za.get(), ui, kDosTime, kDosDate, 0) != 0)
      throw Error(where, "cannot set up member " + name + ": " + archive_error(za.get()));
  }
  if (zip_close(za.get()) != 0)
    throw Error(where, "cannot write zip archive: " + archive_error(za.get()));
  za.release();  // zip_close freed it
  file.commit();
}

}  // namespace occ
