// .npy / .npz: headers as numpy writes them, all three format versions, and every bad-input path.
#include <cstring>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "scenes/atomic_file.h"
#include "scenes/error.h"
#include "scenes/npy.h"
#include "test_util.h"

namespace occ {
namespace {

std::string as_string(const std::vector<uint8_t>& v) {
  return std::string(v.begin(), v.end());
}

// An .npy image with an arbitrary header and version, for parser tests.
std::vector<uint8_t> make_npy(int major, const std::string& header, const std::string& data) {
  std::string s = std::string("\x93NUMPY", 6);
  s += char(major);
  s += char(0);
  uint32_t len = uint32_t(header.size());
  int n = major == 1 ? 2 : 4;
  for (int i = 0; i < n; ++i) s += char(uint8_t(len >> (8 * i)));
  s += header + data;
  return std::vector<uint8_t>(s.begin(), s.end());
}

NpyArray parse(const std::vector<uint8_t>& v) {
  return parse_npy(v.data(), v.size(), "test.npy");
}

// numpy 1.24's np.save headers (python3 -c "np.save(buf, np.zeros((200,200,16),np.uint8))" ...).
TEST(Npy, SerializeMatchesNumpyHeaderBytes) {
  NpyArray a = make_u8_array({200, 200, 16}, std::vector<uint8_t>(640000, 17));
  std::vector<uint8_t> bytes = serialize_npy(a);
  ASSERT_EQ(bytes.size(), 640128u);
  std::string expected_header =
      "{'descr': '|u1', 'fortran_order': False, 'shape': (200, 200, 16), }";
  expected_header.append(128 - 10 - 1 - expected_header.size(), ' ');
  expected_header += '\n';
  EXPECT_EQ(as_string(bytes).substr(0, 128),
            std::string("\x93NUMPY\x01\x00\x76\x00", 10) + expected_header);

  NpyArray f4{"<f4", {5}, false, std::vector<uint8_t>(20, 0)};
  EXPECT_EQ(serialize_npy(f4).size(), 148u);
  EXPECT_NE(as_string(serialize_npy(f4)).find("'shape': (5,), }"), std::string::npos);
  NpyArray scalar{"<i8", {}, false, std::vector<uint8_t>(8, 0)};
  EXPECT_EQ(serialize_npy(scalar).size(), 136u);
  EXPECT_NE(as_string(serialize_npy(scalar)).find("'shape': (), }"), std::string::npos);
  NpyArray fortran{">i2", {3, 4}, true, std::vector<uint8_t>(24, 0)};
  EXPECT_EQ(serialize_npy(fortran).size(), 152u);
  EXPECT_NE(as_string(serialize_npy(fortran)).find("'fortran_order': True"), std::string::npos);
  NpyArray empty{"|b1", {0}, false, {}};
  EXPECT_EQ(serialize_npy(empty).size(), 128u);
}

TEST(Npy, RoundTripThroughParse) {
  NpyArray a{"<f8", {2, 3}, false, {}};
  for (int i = 0; i < 6; ++i) {
    double v = i * 1.5 - 2;
    const auto* p = reinterpret_cast<const uint8_t*>(&v);
    a.data.insert(a.data.end(), p, p + 8);
  }
  NpyArray b = parse(serialize_npy(a));
  EXPECT_EQ(b.descr, "<f8");
  EXPECT_EQ(b.shape, (std::vector<size_t>{2, 3}));
  EXPECT_FALSE(b.fortran_order);
  EXPECT_EQ(b.data, a.data);
  EXPECT_EQ(b.element_count(), 6u);
  EXPECT_EQ(b.item_size(), 8u);
}

TEST(Npy, ParsesVersions1To3AndHeaderForms) {
  const std::string data = "\x01\x02\x03\x04";
  for (int major : {1, 2, 3}) {
    NpyArray a =
        parse(make_npy(major, "{'descr': '|u1', 'fortran_order': False, 'shape': (4,), }\n", data));
    EXPECT_EQ(a.shape, std::vector<size_t>{4}) << "version " << major;
    EXPECT_EQ(as_string(a.data), data);
  }
  // Key order, double quotes, no trailing comma, spaces, () and Python 2 long literals.
  NpyArray b = parse(
      make_npy(1, "{\"shape\": (2, 2), \"fortran_order\": True, \"descr\": \"|u1\"}   \n", data));
  EXPECT_TRUE(b.fortran_order);
  EXPECT_EQ(b.shape, (std::vector<size_t>{2, 2}));
  NpyArray c = parse(make_npy(1, "{'descr': '<u4', 'fortran_order': False, 'shape': ()}\n", data));
  EXPECT_TRUE(c.shape.empty());
  EXPECT_EQ(c.element_count(), 1u);
  NpyArray d =
      parse(make_npy(1, "{'descr': '|u1', 'fortran_order': False, 'shape': (4L,)}\n", data));
  EXPECT_EQ(d.shape, std::vector<size_t>{4});
}

void expect_parse_error(const std::vector<uint8_t>& bytes, const std::string& fragment) {
  try {
    parse(bytes);
    ADD_FAILURE() << "expected an error containing '" << fragment << "'";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("test.npy"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(Npy, RejectsBadInputWithClearErrors) {
  const std::string hdr = "{'descr': '|u1', 'fortran_order': False, 'shape': (4,), }\n";
  expect_parse_error({'n', 'o', 'p', 'e', 0, 0, 0, 0, 0, 0}, "magic");
  expect_parse_error(make_npy(4, hdr, "abcd"), "version 4.0");
  auto truncated_header = make_npy(1, hdr, "");
  truncated_header.resize(20);
  expect_parse_error(truncated_header, "truncated .npy header");
  expect_parse_error(make_npy(1, hdr, "ab"), "truncated .npy data");
  expect_parse_error(make_npy(1, "{'descr': '|u1', 'shape': (4,)}\n", "abcd"), "must have");
  expect_parse_error(
      make_npy(1, "{'descr': '|u1', 'fortran_order': False, 'shape': (4,), 'x': 1}\n", "abcd"),
      "unexpected key 'x'");
  expect_parse_error(
      make_npy(1, "{'descr': [('a', '<i4')], 'fortran_order': False, 'shape': (1,)}\n", "abcd"),
      "structured dtypes");
  expect_parse_error(
      make_npy(1, "{'descr': '|O', 'fortran_order': False, 'shape': (1,)}\n", "abcdefgh"),
      "object arrays");
  expect_parse_error(
      make_npy(1, "{'descr': '<U8', 'fortran_order': False, 'shape': (1,)}\n", "abcd"),
      "unsupported dtype '<U8'");
  expect_parse_error(make_npy(1, "{'descr': '|u1', 'fortran_order': 0, 'shape': (4,)}\n", "abcd"),
                     "True or False");
  expect_parse_error(
      make_npy(1, "{'descr': '|u1', 'fortran_order': False, 'shape': (-4,)}\n", "abcd"),
      "non-negative integers");
  expect_parse_error(make_npy(1, "{'descr': '|u1', 'fortran_order': False, 'shape': (4,)", "abcd"),
                     "bad .npy header");
  expect_parse_error(make_npy(1,
                              "{'descr': '|u1', 'fortran_order': False, 'shape': (99999999999, "
                              "99999999999, 99999999999)}\n",
                              ""),
                     "overflows");
}

TEST(Npy, SerializeRejectsInconsistentArrays) {
  NpyArray bad{"<f4", {3}, false, std::vector<uint8_t>(8)};
  EXPECT_THROW(serialize_npy(bad), Error);
  NpyArray unknown{"<U4", {1}, false, std::vector<uint8_t>(16)};
  EXPECT_THROW(serialize_npy(unknown), Error);
  EXPECT_THROW(make_u8_array({2, 2}, {1, 2, 3}), Error);
}

TEST(Npy, FileReadWrite) {
  test::TempDir dir;
  NpyArray a = make_u8_array({2, 3}, {1, 2, 3, 4, 5, 6});
  write_npy(dir.path() / "a.npy", a);
  NpyArray b = read_npy(dir.path() / "a.npy");
  EXPECT_EQ(b.data, a.data);
  EXPECT_EQ(b.shape, a.shape);
  EXPECT_THROW(read_npy(dir.path() / "missing.npy"), Error);
}

TEST(Npz, RoundTripCompressedAndStored) {
  test::TempDir dir;
  std::map<std::string, NpyArray> m;
  m["semantics"] = make_u8_array({4, 4, 2}, std::vector<uint8_t>(32, 17));
  m["mask"] = make_u8_array({4, 4, 2}, std::vector<uint8_t>(32, 1));
  m["vector"] = NpyArray{"<f4", {2}, false, std::vector<uint8_t>(8, 7)};
  for (bool compress : {true, false}) {
    auto path = dir.path() / (compress ? "c.npz" : "s.npz");
    write_npz(path, m, compress);
    auto back = read_npz(path);
    ASSERT_EQ(back.size(), 3u);
    for (const auto& [name, arr] : m) {
      ASSERT_TRUE(back.count(name)) << name;
      EXPECT_EQ(back[name].data, arr.data);
      EXPECT_EQ(back[name].shape, arr.shape);
      EXPECT_EQ(back[name].descr, arr.descr);
    }
  }
  // An archive with no members is still a valid (empty) zip.
  write_npz(dir.path() / "empty.npz", {});
  EXPECT_TRUE(read_npz(dir.path() / "empty.npz").empty());
}

TEST(Npz, SameArraysGiveSameBytes) {
  test::TempDir dir;
  std::map<std::string, NpyArray> m;
  m["semantics"] = make_u8_array({8, 8, 4}, std::vector<uint8_t>(256, 3));
  write_npz(dir.path() / "a.npz", m);
  write_npz(dir.path() / "b.npz", m);
  std::string a = read_file(dir.path() / "a.npz");
  EXPECT_EQ(a, read_file(dir.path() / "b.npz"));
  // The members' DOS time and date are fixed at 1980-01-01 00:00 (local header bytes 10..13),
  // so the bytes do not depend on when or where the file was written.
  ASSERT_GT(a.size(), 14u);
  EXPECT_EQ(a.substr(0, 4), std::string("PK\x03\x04"));
  EXPECT_EQ(a.substr(10, 4), std::string("\x00\x00\x21\x00", 4));
}

void expect_npz_error(const std::filesystem::path& path, const std::string& fragment) {
  try {
    read_npz(path);
    ADD_FAILURE() << "expected an error containing '" << fragment << "'";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(Npz, RejectsBadArchives) {
  test::TempDir dir;
  write_text_atomic(dir.path() / "text.npz", "this is not a zip file at all\n");
  expect_npz_error(dir.path() / "text.npz", "not a zip archive");
  expect_npz_error(dir.path() / "missing.npz", "does not exist");

  std::map<std::string, NpyArray> m;
  std::vector<uint8_t> noise(20000);
  for (size_t i = 0; i < noise.size(); ++i) noise[i] = uint8_t((i * 2654435761u) >> 13);
  m["semantics"] = make_u8_array({20000}, noise);
  write_npz(dir.path() / "good.npz", m);
  std::string bytes = read_file(dir.path() / "good.npz");
  // Cut off the central directory: no longer a readable archive.
  write_text_atomic(dir.path() / "truncated.npz", bytes.substr(0, bytes.size() / 2));
  expect_npz_error(dir.path() / "truncated.npz", "truncated");
  // Flip bytes inside the deflated member: CRC or inflate error, never a crash.
  std::string corrupt = bytes;
  for (size_t i = 200; i < 260; ++i) corrupt[i] = char(corrupt[i] ^ 0x5a);
  write_text_atomic(dir.path() / "corrupt.npz", corrupt);
  EXPECT_THROW(read_npz(dir.path() / "corrupt.npz"), Error);
}

}  // namespace
}  // namespace occ
