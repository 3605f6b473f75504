// .npz archives: a zip of "<name>.npy" members (numpy.savez stores, savez_compressed deflates).
// libzip does the zip work (directory, headers, CRCs); deflate itself goes through libdeflate,
// which inflates Occ3D frames about 5x faster than zlib: libzip hands us the raw deflate stream of
// a member (ZIP_FL_COMPRESSED) and, when writing, takes our pre-deflated bytes through a source
// whose stat says "already deflated", so it copies them as they are.
#include <algorithm>
#include <cstring>
#include <memory>

#include <libdeflate.h>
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

struct DecompressorFree {
  void operator()(libdeflate_decompressor* d) const { libdeflate_free_decompressor(d); }
};
struct CompressorFree {
  void operator()(libdeflate_compressor* c) const { libdeflate_free_compressor(c); }
};

std::string zip_error_text(int code) {
  zip_error_t e;
  zip_error_init_with_code(&e, code);
  std::string s = zip_error_strerror(&e);
  zip_error_fini(&e);
  return s;
}

std::string archive_error(zip_t* z) {
  return zip_error_strerror(zip_get_error(z));
}

bool ends_with(const std::string& s, const char* suffix) {
  size_t n = std::strlen(suffix);
  return s.size() >= n && s.compare(s.size() - n, n, suffix) == 0;
}

// A libzip source of bytes that are already deflated: its stat reports the deflate method, CRC
// and both sizes, so zip_close copies the bytes instead of compressing them again.
struct Predeflated {
  std::vector<uint8_t> data;  // raw deflate stream
  zip_uint64_t size = 0;      // uncompressed size
  zip_uint32_t crc = 0;
  zip_uint64_t offset = 0;
  zip_error_t error;

  Predeflated() { zip_error_init(&error); }
  ~Predeflated() { zip_error_fini(&error); }
  Predeflated(const Predeflated&) = delete;
  Predeflated& operator=(const Predeflated&) = delete;
};

zip_int64_t predeflated_callback(void* user, void* data, zip_uint64_t len, zip_source_cmd_t cmd) {
  auto* p = static_cast<Predeflated*>(user);
  switch (cmd) {
    case ZIP_SOURCE_OPEN:
      p->offset = 0;
      return 0;
    case ZIP_SOURCE_READ: {
      zip_uint64_t n = std::min<zip_uint64_t>(len, p->data.size() - p->offset);
      std::memcpy(data, p->data.data() + p->offset, size_t(n));
      p->offset += n;
      return zip_int64_t(n);
    }
    case ZIP_SOURCE_CLOSE:
      return 0;
    case ZIP_SOURCE_STAT: {
      auto* st = ZIP_SOURCE_GET_ARGS(zip_stat_t, data, len, &p->error);
      if (!st) return -1;
      zip_stat_init(st);
      st->valid = ZIP_STAT_SIZE | ZIP_STAT_COMP_SIZE | ZIP_STAT_CRC | ZIP_STAT_COMP_METHOD;
      st->size = p->size;
      st->comp_size = p->data.size();
      st->crc = p->crc;
      st->comp_method = ZIP_CM_DEFLATE;
      return sizeof(*st);
    }
    case ZIP_SOURCE_ERROR:
      return zip_error_to_data(&p->error, data, len);
    case ZIP_SOURCE_FREE:
      return 0;  // owned by write_npz
    case ZIP_SOURCE_SUPPORTS:
      return zip_source_make_command_bitmap(ZIP_SOURCE_OPEN, ZIP_SOURCE_READ, ZIP_SOURCE_CLOSE,
                                            ZIP_SOURCE_STAT, ZIP_SOURCE_ERROR, ZIP_SOURCE_FREE, -1);
    default:
      zip_error_set(&p->error, ZIP_ER_OPNOTSUPP, 0);
      return -1;
  }
}

// DOS date of 1980-01-01 00:00: archives do not depend on when (or in which time zone) they
// were written, so the same arrays always give the same bytes.
constexpr zip_uint16_t kDosDate = (0 << 9) | (1 << 5) | 1;
constexpr zip_uint16_t kDosTime = 0;
// libdeflate level 4: on the real Occ3D frame it writes the three members in ~15 ms (level 6,
// numpy's zlib default, takes ~24 ms) for a file 8 % larger (77 vs 71 kB). Writing speed matters:
// the generator writes every frame of a nuScenes-sized set.
constexpr int kDeflateLevel = 4;

}  // namespace

std::map<std::string, NpyArray> parse_npz(const void* bytes, size_t size,
                                          const std::string& where) {
  if (size > kMaxArrayBytes)
    throw Error(where, "archive of " + std::to_string(size) + " bytes is over the " +
                           std::to_string(kMaxArrayBytes >> 20) + " MiB limit for arrays");
  zip_error_t error;
  zip_error_init(&error);
  zip_source_t* source = zip_source_buffer_create(bytes, size, 0, &error);
  if (!source) {
    std::string text = zip_error_strerror(&error);
    zip_error_fini(&error);
    throw Error(where, "cannot read the archive: " + text);
  }
  Archive za(zip_open_from_source(source, ZIP_RDONLY, &error));
  if (!za) {
    zip_source_free(source);  // still ours when the open fails
    const int code = zip_error_code_zip(&error);
    zip_error_fini(&error);
    if (code == ZIP_ER_NOZIP && !(size >= 4 && std::memcmp(bytes, "PK\x03\x04", 4) == 0))
      throw Error(where, "not a zip archive (an .npz must be a zip of .npy members)");
    throw Error(where, "damaged or truncated zip archive: " + zip_error_text(code));
  }
  zip_error_fini(&error);
  zip_int64_t n = zip_get_num_entries(za.get(), 0);
  // Pass 1: every member's sizes, from the (untrusted) directory, are checked before anything is
  // allocated or inflated; the limit is on the total, since members may share one bomb's data.
  struct Entry {
    zip_uint64_t index;
    zip_stat_t st;
    std::string name;
    bool deflated;
  };
  std::vector<Entry> entries;
  uint64_t inflated_total = 0;
  for (zip_int64_t i = 0; i < n; ++i) {
    zip_stat_t st;
    zip_stat_init(&st);
    if (zip_stat_index(za.get(), zip_uint64_t(i), 0, &st) != 0)
      throw Error(where,
                  "cannot read zip entry " + std::to_string(i) + ": " + archive_error(za.get()));
    std::string name = st.name ? st.name : "";
    // numpy.load parses only .npy members; others are not arrays.
    if (!ends_with(name, ".npy")) continue;
    const std::string member_where = where + " (member " + name + ")";
    if (!(st.valid & ZIP_STAT_SIZE)) throw Error(member_where, "zip entry has no size");
    const bool deflated = (st.valid & ZIP_STAT_COMP_METHOD) && st.comp_method == ZIP_CM_DEFLATE &&
                          (st.valid & ZIP_STAT_COMP_SIZE) && (st.valid & ZIP_STAT_CRC);
    // Sizes come from the (untrusted) directory: check them before allocating anything.
    if ((st.valid & ZIP_STAT_COMP_SIZE) && st.comp_size > size)
      throw Error(member_where, "damaged zip entry: it declares " + std::to_string(st.comp_size) +
                                    " compressed bytes in a " + std::to_string(size) +
                                    "-byte archive");
    // numpy writes stored (savez) and deflated (savez_compressed) members only. Other methods
    // would let a tiny entry declare any size, with no bound to check it against.
    const bool stored = (st.valid & ZIP_STAT_COMP_METHOD) && st.comp_method == ZIP_CM_STORE &&
                        (st.valid & ZIP_STAT_COMP_SIZE);
    if (!deflated && !stored)
      throw Error(member_where, "unsupported zip compression method " +
                                    std::to_string(int(st.comp_method)) +
                                    " (numpy writes stored or deflated members)");
    // Deflate expands at most ~1032:1; a larger declared size is a damaged (or hostile) header.
    const zip_uint64_t max_size = deflated ? st.comp_size * 1032 + 1024 : st.comp_size;
    if (st.size > max_size)
      throw Error(member_where, "damaged zip entry: it declares " + std::to_string(st.size) +
                                    " bytes from " + std::to_string(st.comp_size) + " compressed");
    inflated_total += st.size;
    if (inflated_total > kMaxArrayBytes)
      throw Error(where, "members declare " + std::to_string(inflated_total) +
                             " bytes or more, over the " + std::to_string(kMaxArrayBytes >> 20) +
                             " MiB limit for arrays (a zip bomb?)");
    entries.push_back({zip_uint64_t(i), st, name, deflated});
  }

  // Pass 2: read and check each member.
  std::map<std::string, NpyArray> out;
  std::vector<uint8_t> compressed;
  std::unique_ptr<libdeflate_decompressor, DecompressorFree> inflater;
  for (const Entry& e : entries) {
    const zip_stat_t& st = e.st;
    const zip_uint64_t i = e.index;
    const std::string& name = e.name;
    const bool deflated = e.deflated;
    const std::string member_where = where + " (member " + name + ")";
    std::vector<uint8_t> buffer(size_t(st.size));  // becomes the array's data
    if (deflated) {
      // Raw deflate stream -> libdeflate -> CRC check against the central directory.
      Member f(zip_fopen_index(za.get(), i, ZIP_FL_COMPRESSED));
      if (!f) throw Error(member_where, "cannot open: " + archive_error(za.get()));
      compressed.resize(size_t(st.comp_size));
      zip_int64_t got = st.comp_size ? zip_fread(f.get(), compressed.data(), st.comp_size) : 0;
      if (got < 0 || zip_uint64_t(got) != st.comp_size)
        throw Error(member_where, "truncated: the archive ends inside this member");
      if (!inflater) inflater.reset(libdeflate_alloc_decompressor());
      if (!inflater) throw Error(member_where, "out of memory");
      size_t actual = 0;
      libdeflate_result r =
          libdeflate_deflate_decompress(inflater.get(), compressed.data(), compressed.size(),
                                        buffer.data(), buffer.size(), &actual);
      if (r != LIBDEFLATE_SUCCESS || actual != buffer.size())
        throw Error(member_where, "damaged or truncated deflate data");
      if (uint32_t(libdeflate_crc32(0, buffer.data(), buffer.size())) != st.crc)
        throw Error(member_where, "CRC mismatch: the member is damaged");
    } else {
      // Stored (numpy.savez): libzip reads it and checks the CRC.
      Member f(zip_fopen_index(za.get(), i, 0));
      if (!f) throw Error(member_where, "cannot open: " + archive_error(za.get()));
      zip_int64_t got = st.size ? zip_fread(f.get(), buffer.data(), st.size) : 0;
      if (got < 0)
        throw Error(member_where, std::string("damaged or truncated: ") +
                                      zip_error_strerror(zip_file_get_error(f.get())));
      if (zip_uint64_t(got) != st.size)
        throw Error(member_where, "truncated: read " + std::to_string(got) + " of " +
                                      std::to_string(st.size) + " bytes");
    }
    out[name.substr(0, name.size() - 4)] = parse_npy(std::move(buffer), member_where);
  }
  return out;
}

std::map<std::string, NpyArray> read_npz(const std::filesystem::path& path) {
  const std::string where = path.string();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw Error(where, "file does not exist");
  const std::string bytes = read_file(path, kMaxArrayBytes, "arrays (.npy and .npz)");
  return parse_npz(bytes.data(), bytes.size(), where);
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
  // Deflate the members before libzip sees them (see Predeflated).
  // Declared before the archive so that it outlives it: zip_close reads these sources.
  std::vector<Predeflated> deflated(compress ? images.size() : 0);
  if (compress) {
    std::unique_ptr<libdeflate_compressor, CompressorFree> deflater(
        libdeflate_alloc_compressor(kDeflateLevel));
    if (!deflater) throw Error(where, "out of memory");
    for (size_t k = 0; k < images.size(); ++k) {
      Predeflated& p = deflated[k];
      p.size = images[k].size();
      p.crc = uint32_t(libdeflate_crc32(0, images[k].data(), images[k].size()));
      p.data.resize(libdeflate_deflate_compress_bound(deflater.get(), images[k].size()));
      size_t n = libdeflate_deflate_compress(deflater.get(), images[k].data(), images[k].size(),
                                             p.data.data(), p.data.size());
      if (n == 0) throw Error(where, "deflate failed");
      p.data.resize(n);
    }
  }
  AtomicFile file(path);
  int code = 0;
  Archive za(zip_open(file.temp_path().c_str(), ZIP_CREATE | ZIP_TRUNCATE, &code));
  if (!za) throw Error(where, "cannot create zip archive: " + zip_error_text(code));
  size_t k = 0;
  for (const auto& [name, array] : members) {
    const size_t index = k++;
    zip_source_t* src =
        compress ? zip_source_function(za.get(), predeflated_callback, &deflated[index])
                 : zip_source_buffer(za.get(), images[index].data(), images[index].size(), 0);
    if (!src) throw Error(where, "cannot add member " + name + ": " + archive_error(za.get()));
    zip_int64_t idx = zip_file_add(za.get(), (name + ".npy").c_str(), src, ZIP_FL_ENC_UTF_8);
    if (idx < 0) {
      zip_source_free(src);
      throw Error(where, "cannot add member " + name + ": " + archive_error(za.get()));
    }
    auto ui = zip_uint64_t(idx);
    if (zip_set_file_compression(za.get(), ui, compress ? ZIP_CM_DEFLATE : ZIP_CM_STORE, 0) != 0 ||
        zip_file_set_dostime(za.get(), ui, kDosTime, kDosDate, 0) != 0)
      throw Error(where, "cannot set up member " + name + ": " + archive_error(za.get()));
  }
  if (zip_close(za.get()) != 0)
    throw Error(where, "cannot write zip archive: " + archive_error(za.get()));
  za.release();  // zip_close freed it
  file.commit();
}

}  // namespace occ
