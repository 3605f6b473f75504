// Hostile sizes (docs/ROBUSTNESS.md, "Limits"): each is refused with an occ::Error that names the
// limit, and AllocationProbe shows that nothing near the claimed size was allocated first.
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <unistd.h>

#include <gtest/gtest.h>
#include <zlib.h>

#include "allocation_probe.h"
#include "analysis/forecast_io.h"
#include "analysis/qa_metrics.h"
#include "model/safetensors.h"
#include "model/token_io.h"
#include "model/tokenizer_config.h"
#include "scenes/error.h"
#include "scenes/json_limits.h"
#include "scenes/npy.h"
#include "scenes/occ3d_io.h"

namespace fs = std::filesystem;
using occ::test::AllocationProbe;

namespace {

constexpr size_t kSmall = size_t(16) << 20;  // no refusal may allocate more than 16 MB

// Runs `f`, expects an occ::Error containing every fragment, and returns the largest allocation.
template <typename F>
size_t expect_refused(F&& f, std::vector<std::string> fragments) {
  AllocationProbe probe;
  try {
    f();
    ADD_FAILURE() << "accepted (expected: " << fragments.front() << ")";
  } catch (const occ::Error& e) {
    for (const auto& s : fragments)
      EXPECT_NE(std::string(e.what()).find(s), std::string::npos) << e.what();
  }
  return probe.largest();
}

struct TempDir {
  fs::path path = fs::temp_directory_path() / ("occ_limits_" + std::to_string(::getpid()));
  TempDir() { fs::create_directories(path); }
  ~TempDir() { fs::remove_all(path); }
};

std::string npy_image(const std::string& header, size_t payload) {
  std::string h = header;
  while ((10 + h.size() + 1) % 64) h += ' ';
  h += '\n';
  std::string out = "\x93NUMPY\x01";
  out += '\0';
  out += char(h.size() & 0xff);
  out += char(h.size() >> 8);
  return out + h + std::string(payload, '\0');
}

// A zip written byte by byte, so that its directory can lie.
struct ZipEntry {
  std::string name;
  uint32_t crc, comp_size, size;
  uint32_t local_offset;  // entries may share one local record (an overlapping bomb)
};

void put16(std::string& s, uint32_t v) {
  s += char(v & 0xff);
  s += char((v >> 8) & 0xff);
}
void put32(std::string& s, uint32_t v) {
  put16(s, v & 0xffff);
  put16(s, v >> 16);
}

std::string local_record(const ZipEntry& e, const std::string& data) {
  std::string s;
  put32(s, 0x04034b50);
  put16(s, 20);
  put16(s, 0);
  put16(s, 8);  // deflate
  put16(s, 0);
  put16(s, 0x21);
  put32(s, e.crc);
  put32(s, e.comp_size);
  put32(s, e.size);
  put16(s, uint32_t(e.name.size()));
  put16(s, 0);
  return s + e.name + data;
}

std::string directory(const std::vector<ZipEntry>& entries, uint32_t offset) {
  std::string cd;
  for (const auto& e : entries) {
    put32(cd, 0x02014b50);
    put16(cd, 20);
    put16(cd, 20);
    put16(cd, 0);
    put16(cd, 8);
    put16(cd, 0);
    put16(cd, 0x21);
    put32(cd, e.crc);
    put32(cd, e.comp_size);
    put32(cd, e.size);
    put16(cd, uint32_t(e.name.size()));
    put16(cd, 0);
    put16(cd, 0);
    put16(cd, 0);
    put16(cd, 0);
    put32(cd, 0);
    put32(cd, e.local_offset);
    cd += e.name;
  }
  std::string end;
  put32(end, 0x06054b50);
  put16(end, 0);
  put16(end, 0);
  put16(end, uint32_t(entries.size()));
  put16(end, uint32_t(entries.size()));
  put32(end, uint32_t(cd.size()));
  put32(end, offset);
  put16(end, 0);
  return cd + end;
}

// A real deflate bomb: `mib` MiB of zeros, deflated 1 MiB at a time with full flushes so that
// every chunk's output is the same bytes (about 1 kB each), then a final empty block.
std::string zero_bomb(uint32_t mib, uint32_t& crc) {
  const std::vector<uint8_t> zeros(1 << 20, 0);
  z_stream z{};
  EXPECT_EQ(deflateInit2(&z, 9, Z_DEFLATED, -15, 9, Z_DEFAULT_STRATEGY), Z_OK);
  auto run = [&](const uint8_t* in, size_t n, int flush) {
    std::string out(n / 100 + 4096, '\0');
    z.next_in = const_cast<uint8_t*>(in);
    z.avail_in = uInt(n);
    z.next_out = reinterpret_cast<Bytef*>(out.data());
    z.avail_out = uInt(out.size());
    EXPECT_NE(deflate(&z, flush), Z_STREAM_ERROR);
    EXPECT_EQ(z.avail_in, 0u);
    out.resize(out.size() - z.avail_out);
    return out;
  };
  const std::string first = run(zeros.data(), zeros.size(), Z_FULL_FLUSH);
  const std::string chunk = run(zeros.data(), zeros.size(), Z_FULL_FLUSH);
  const std::string tail = run(nullptr, 0, Z_FINISH);
  deflateEnd(&z);
  std::string stream = first;
  for (uint32_t i = 1; i < mib; ++i) stream += chunk;
  stream += tail;
  const uLong one = crc32(0, zeros.data(), uInt(zeros.size()));
  crc = uint32_t(one);
  for (uint32_t i = 1; i < mib; ++i) crc = uint32_t(crc32_combine(crc, one, long(zeros.size())));
  return stream;
}

std::string bomb_zip(uint32_t mib, int copies) {
  uint32_t crc = 0;
  const std::string data = zero_bomb(mib, crc);
  ZipEntry e{"bomb.npy", crc, uint32_t(data.size()), uint32_t(uint64_t(mib) << 20), 0};
  const std::string local = local_record(e, data);
  std::vector<ZipEntry> entries;
  for (int c = 0; c < copies; ++c) {
    ZipEntry copy = e;
    copy.name = c ? "bomb" + std::to_string(c) + ".npy" : e.name;
    entries.push_back(copy);
  }
  return local + directory(entries, uint32_t(local.size()));
}

// A sparse file of `bytes` bytes that starts with `head`: no disk space, no time to write.
void sparse_file(const fs::path& p, const std::string& head, uint64_t bytes) {
  std::ofstream(p, std::ios::binary) << head;
  fs::resize_file(p, bytes);
}

}  // namespace

TEST(Limits, NpyHeaderClaimingTeraElementsIsRefusedBeforeAllocating) {
  const std::string image =
      npy_image("{'descr': '|u1', 'fortran_order': False, 'shape': (1000000000000,), }", 16);
  EXPECT_LT(expect_refused([&] { occ::parse_npy(image.data(), image.size(), "huge.npy"); },
                           {"huge.npy", "needs 1000000000000 bytes, found 16"}),
            kSmall);
  // The same inside an .npz member, and as a token grid.
  const std::string shape2 =
      npy_image("{'descr': '<i2', 'fortran_order': False, 'shape': (1000000, 1000000), }", 16);
  EXPECT_LT(expect_refused(
                [&] { occ::model::parse_token_npy(shape2.data(), shape2.size(), "tokens.npy"); },
                {"tokens.npy", "needs 2000000000000 bytes"}),
            kSmall);
}

TEST(Limits, NpyHeaderLengthAndDimensionsAreBounded) {
  std::string image = npy_image("{'descr': '|u1', 'fortran_order': False, 'shape': (1,), }", 1);
  image[6] = 2;  // version 2.0: a 4-byte header length
  image.insert(10, 2, '\0');
  image[8] = char(0xf0), image[9] = char(0xff), image[10] = char(0xff), image[11] = char(0x7f);
  EXPECT_LT(expect_refused([&] { occ::parse_npy(image.data(), image.size(), "long.npy"); },
                           {"long.npy", "over the limit of 65536"}),
            kSmall);
  std::string dims = "(";
  for (int i = 0; i < 65; ++i) dims += "1,";
  const std::string many =
      npy_image("{'descr': '|u1', 'fortran_order': False, 'shape': " + dims + "), }", 1);
  expect_refused([&] { occ::parse_npy(many.data(), many.size(), "dims.npy"); },
                 {"dims.npy", "limit of 64 dimensions"});
}

TEST(Limits, ZipDirectoryDeclaringMoreThanDeflateCanHoldIsRefused) {
  // 4 GB declared from 100 compressed bytes: more than deflate's 1032:1 can expand.
  ZipEntry e{"semantics.npy", 0, 100, 4000000000u, 0};
  const std::string local = local_record(e, std::string(100, '\0'));
  const std::string zip = local + directory({e}, uint32_t(local.size()));
  EXPECT_LT(expect_refused([&] { occ::parse_npz(zip.data(), zip.size(), "liar.npz"); },
                           {"liar.npz", "declares 4000000000 bytes from 100 compressed"}),
            kSmall);
  // A compressed size beyond the archive itself.
  ZipEntry f{"semantics.npy", 0, 0x7fffffff, 16, 0};
  const std::string local2 = local_record(f, "");
  const std::string zip2 = local2 + directory({f}, uint32_t(local2.size()));
  expect_refused([&] { occ::parse_npz(zip2.data(), zip2.size(), "liar.npz"); },
                 {"liar.npz", "compressed bytes in a"});
}

TEST(Limits, ZipBombIsRefusedBeforeInflating) {
  // The small bomb is real: it inflates (to zeros, which are then not a .npy array).
  const std::string small = bomb_zip(4, 1);
  expect_refused([&] { occ::parse_npz(small.data(), small.size(), "small-bomb.npz"); },
                 {"small-bomb.npz", "not a .npy array"});
  // 3 GiB of zeros in 3 MB: over the 2 GiB limit on what an archive's members declare.
  const std::string bomb = bomb_zip(3072, 1);
  ASSERT_LT(bomb.size(), size_t(4) << 20);
  EXPECT_LT(expect_refused([&] { occ::parse_npz(bomb.data(), bomb.size(), "bomb.npz"); },
                           {"bomb.npz", "over the 2048 MiB limit for arrays"}),
            kSmall);
  // Overlapping entries: three 1 GiB members that share one stream. Each passes on its own; the
  // total is refused before the first is inflated.
  const std::string overlap = bomb_zip(1024, 3);
  EXPECT_LT(expect_refused([&] { occ::parse_npz(overlap.data(), overlap.size(), "overlap.npz"); },
                           {"overlap.npz", "over the 2048 MiB limit for arrays"}),
            kSmall);
  // Through the labels and forecast readers too.
  expect_refused([&] { occ::parse_labels_npz(bomb.data(), bomb.size(), "labels.npz"); },
                 {"labels.npz", "zip bomb"});
  expect_refused([&] { occ::parse_forecast(bomb.data(), bomb.size(), "forecast.npz"); },
                 {"forecast.npz", "zip bomb"});
}

TEST(Limits, TwoGigabyteJsonStringIsRefusedBeforeReading) {
  TempDir dir;
  const uint64_t two_gb = uint64_t(2) << 30;
  sparse_file(dir.path / "occ_infos.json", "{\"scenes\": [], \"notes\": \"", two_gb);
  sparse_file(dir.path / "questions.json", "{\"questions\": [], \"x\": \"", two_gb);
  sparse_file(dir.path / "forecast.json", "{\"format\": \"occ-forecast\", \"notes\": \"", two_gb);
  sparse_file(dir.path / "config.json", "{\"name\": \"", two_gb);
  const std::string limit = "over the 1073741824-byte limit for JSON files";
  EXPECT_LT(expect_refused([&] { occ::read_dataset(dir.path); }, {"occ_infos.json", limit}),
            kSmall);
  EXPECT_LT(expect_refused([&] { occ::read_qa_questions(dir.path / "questions.json"); },
                           {"questions.json", limit}),
            kSmall);
  EXPECT_LT(
      expect_refused([&] { occ::read_forecast_manifest(dir.path); }, {"forecast.json", limit}),
      kSmall);
  EXPECT_LT(expect_refused(
                [&] { occ::model::load_tokenizer_config((dir.path / "config.json").string()); },
                {"config.json", limit}),
            kSmall);
  // A string under the file limit but over the one-string limit, in memory.
  const std::string text = "{\"format\": \"occ-forecast\", \"notes\": \"" +
                           std::string((size_t(16) << 20) + 1, 'x') + "\"}";
  expect_refused([&] { occ::parse_forecast_manifest(text, "notes.json"); },
                 {"notes.json", "over the 16 MiB limit for one string"});
}

TEST(Limits, DeepNestingIsRefusedByEveryJsonReader) {
  const std::string deep = std::string(100000, '[') + std::string(100000, ']');
  const std::string fragment = "nesting is deeper than the limit of 128 levels";
  // The info file is read by simdjson, whose own limit (1024 levels, parsed without recursion)
  // refuses it.
  expect_refused([&] { occ::parse_dataset_info("{\"scenes\": " + deep + "}", "occ_infos.json"); },
                 {"occ_infos.json", "too deep"});
  expect_refused([&] { occ::parse_qa_questions(deep, "q.json"); }, {fragment});
  expect_refused([&] { occ::parse_qa_predictions(deep, "p.json"); }, {fragment});
  expect_refused([&] { occ::parse_forecast_manifest(deep, "forecast.json"); }, {fragment});
  expect_refused([&] { occ::model::TokenizerConfig::from_json(deep, "config.json"); }, {fragment});
  expect_refused([&] { occ::model::parse_token_cache(deep, "tokens.json", "", 0, "tokens.npy"); },
                 {fragment});
  std::string st(8, '\0');
  const uint64_t n = deep.size();
  for (int i = 0; i < 8; ++i) st[size_t(i)] = char(uint8_t(n >> (8 * i)));
  st += deep;
  expect_refused(
      [&] {
        occ::model::parse_safetensors(reinterpret_cast<const uint8_t*>(st.data()), st.size(),
                                      "w.safetensors");
      },
      {"w.safetensors", fragment});
  // 128 levels are fine (and well beyond any of our formats).
  occ::check_json_limits(std::string(128, '[') + std::string(128, ']'), "ok.json");
}

TEST(Limits, HostileSizesInHeadersAndConfigsAreRefused) {
  // safetensors: a 10^12-element tensor whose offsets claim 4 bytes.
  const std::string header =
      R"({"w": {"dtype": "F32", "shape": [1000000, 1000000], "data_offsets": [0, 4]}})";
  std::string st(8, '\0');
  st[0] = char(header.size());
  st += header + std::string(4, '\0');
  EXPECT_LT(expect_refused(
                [&] {
                  occ::model::parse_safetensors(reinterpret_cast<const uint8_t*>(st.data()),
                                                st.size(), "w.safetensors");
                },
                {"w.safetensors", "need 4000000000000"}),
            kSmall);
  // Token cache index: a 10^9-token side.
  expect_refused(
      [&] {
        occ::model::parse_token_cache(
            R"({"format": "occllama-token-cache", "height": 1000000000, "width": 2, "codebook_size": 8, "frames": []})",
            "tokens.json", "", 0, "tokens.npy");
      },
      {"tokens.json", "\"height\" must be an integer in 1..4096"});
  // Tokenizer config: a network a billion channels wide.
  expect_refused(
      [&] {
        occ::model::TokenizerConfig::from_json(R"({"latent_channels": 1000000000})", "big.json");
      },
      {"big.json", "latent_channels is 1000000000, over the limit of 16384"});
  expect_refused(
      [&] { occ::model::TokenizerConfig::from_json(R"({"grid_x": 1e20})", "float.json"); },
      {"float.json", "grid_x", "expected an integer"});
  // Forecast manifest: a grid of 10^15 voxels.
  expect_refused(
      [&] {
        occ::parse_forecast_manifest(
            R"({"format": "occ-forecast", "version": 1, "method": "m", "horizon": 6,
                "grid": {"shape": [100000, 100000, 100000], "voxel_size": 0.4, "origin": [0, 0, 0]}})",
            "forecast.json");
      },
      {"forecast.json", "over the limit of 4096 voxels per axis"});
}
