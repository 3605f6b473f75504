// The .npy format (numpy/lib/format.py, NEP 1): magic "\x93NUMPY", a version byte pair, a
// little-endian header length (2 bytes in 1.0, 4 in 2.0/3.0), then a Python dict literal with
// 'descr', 'fortran_order' and 'shape', padded with spaces to a 64-byte boundary and ended by
// '\n'; the raw element bytes follow.
#include "scenes/npy.h"

#include <cctype>
#include <cstring>
#include <optional>

#include "scenes/atomic_file.h"
#include "scenes/error.h"

namespace occ {
namespace {

constexpr char kMagic[] = "\x93NUMPY";
constexpr size_t kMagicLen = 6;
constexpr size_t kArrayAlign = 64;
// numpy >= 1.23 leaves room so the growth axis can reach 21 digits without rewriting the file.
constexpr size_t kGrowthAxisMaxDigits = 21;
// numpy.load refuses headers over 10000 bytes (max_header_size, numpy >= 1.24) and arrays of more
// than 64 dimensions (NPY_MAXDIMS in numpy 2); we allow the same dimensions and a larger header.
constexpr size_t kMaxHeaderBytes = 65536;
constexpr size_t kMaxDims = 64;
// Errors quote the header, cut to this many characters.
constexpr size_t kQuotedHeaderChars = 200;

// Parses the header dict, a restricted Python literal: {'key': value, ...} where value is a
// string, True/False, or a tuple of non-negative integers.
class HeaderParser {
 public:
  HeaderParser(std::string_view text, const std::string& where) : s_(text), where_(where) {}

  struct Fields {
    std::optional<std::string> descr;
    std::optional<bool> fortran_order;
    std::optional<std::vector<size_t>> shape;
  };

  Fields parse() {
    Fields f;
    skip_space();
    expect('{');
    skip_space();
    while (peek() != '}') {
      std::string key = parse_string("dict key");
      skip_space();
      expect(':');
      skip_space();
      if (key == "descr") {
        if (peek() == '[') fail("structured dtypes (descr is a list) are not supported");
        f.descr = parse_string("'descr' value");
      } else if (key == "fortran_order") {
        f.fortran_order = parse_bool();
      } else if (key == "shape") {
        f.shape = parse_shape();
      } else {
        fail("unexpected key '" + key + "' in the header");
      }
      skip_space();
      if (peek() == ',') {
        ++pos_;
        skip_space();
      } else if (peek() != '}') {
        fail("expected ',' or '}' in the header dict");
      }
    }
    ++pos_;
    skip_space();
    if (pos_ != s_.size()) fail("unexpected text after the header dict");
    return f;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    const std::string quoted(s_.substr(0, kQuotedHeaderChars));
    throw Error(where_, "bad .npy header: " + what + " (header: " + quoted +
                            (s_.size() > kQuotedHeaderChars ? "..." : "") + ")");
  }
  char peek() const { return pos_ < s_.size() ? s_[pos_] : '\0'; }
  void skip_space() {
    while (pos_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[pos_]))) ++pos_;
  }
  void expect(char c) {
    if (peek() != c) fail(std::string("expected '") + c + "'");
    ++pos_;
  }
  std::string parse_string(const char* what) {
    char quote = peek();
    if (quote != '\'' && quote != '"') fail(std::string("expected a string for ") + what);
    ++pos_;
    std::string out;
    while (pos_ < s_.size() && s_[pos_] != quote) {
      if (s_[pos_] == '\\') fail("escape sequences in header strings are not supported");
      out += s_[pos_++];
    }
    if (pos_ >= s_.size()) fail("unterminated string");
    ++pos_;
    return out;
  }
  bool parse_bool() {
    if (s_.compare(pos_, 4, "True") == 0) {
      pos_ += 4;
      return true;
    }
    if (s_.compare(pos_, 5, "False") == 0) {
      pos_ += 5;
      return false;
    }
    fail("'fortran_order' must be True or False");
  }
  std::vector<size_t> parse_shape() {
    expect('(');
    std::vector<size_t> shape;
    skip_space();
    while (peek() != ')') {
      if (!std::isdigit(static_cast<unsigned char>(peek())))
        fail("'shape' must be a tuple of non-negative integers");
      size_t v = 0;
      while (std::isdigit(static_cast<unsigned char>(peek()))) {
        size_t digit = size_t(peek() - '0');
        if (v > (SIZE_MAX - digit) / 10) fail("dimension too large");
        v = v * 10 + digit;
        ++pos_;
      }
      if (peek() == 'L') ++pos_;  // Python 2 long literal
      if (shape.size() == kMaxDims)
        fail("more than the limit of " + std::to_string(kMaxDims) + " dimensions");
      shape.push_back(v);
      skip_space();
      if (peek() == ',') {
        ++pos_;
        skip_space();
      } else if (peek() != ')') {
        fail("expected ',' or ')' in 'shape'");
      }
    }
    ++pos_;
    return shape;
  }

  std::string_view s_;
  const std::string& where_;
  size_t pos_ = 0;
};

// Item size of a simple dtype string such as "<f4", "|u1", "|b1", "<c16"; 0 if unsupported.
size_t descr_item_size(const std::string& descr) {
  if (descr.size() < 3) return 0;
  char order = descr[0], kind = descr[1];
  if (order != '<' && order != '>' && order != '|' && order != '=') return 0;
  if (std::strchr("biufc", kind) == nullptr) return 0;
  size_t n = 0;
  for (size_t i = 2; i < descr.size(); ++i) {
    if (!std::isdigit(static_cast<unsigned char>(descr[i]))) return 0;
    n = n * 10 + size_t(descr[i] - '0');
    if (n > 64) return 0;
  }
  return n;
}

uint32_t read_le(const uint8_t* p, int bytes) {
  uint32_t v = 0;
  for (int i = bytes - 1; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}

std::string shape_repr(const std::vector<size_t>& shape) {
  // Python's tuple repr: (), (5,), (200, 200, 16).
  std::string s = "(";
  for (size_t i = 0; i < shape.size(); ++i) {
    if (i) s += ", ";
    s += std::to_string(shape[i]);
  }
  if (shape.size() == 1) s += ",";
  return s + ")";
}

bool is_latin1(const std::string& s) {
  for (unsigned char c : s)
    if (c >= 0x80) return false;
  return true;
}

}  // namespace

size_t NpyArray::element_count() const {
  size_t n = 1;
  for (size_t d : shape) n *= d;
  return n;
}

size_t NpyArray::item_size() const {
  return descr_item_size(descr);
}

namespace {

// The header of a .npy image: the array without its data, and where the data lies.
NpyArray parse_npy_header(const void* bytes, size_t size, const std::string& where,
                          size_t& data_offset, size_t& data_bytes) {
  const auto* p = static_cast<const uint8_t*>(bytes);
  if (size < kMagicLen + 2 || std::memcmp(p, kMagic, kMagicLen) != 0)
    throw Error(where, "not a .npy array (missing the \\x93NUMPY magic)");
  int major = p[6], minor = p[7];
  if (minor != 0 || major < 1 || major > 3)
    throw Error(where, "unsupported .npy format version " + std::to_string(major) + "." +
                           std::to_string(minor) + " (1.0, 2.0 and 3.0 are supported)");
  int len_bytes = major == 1 ? 2 : 4;
  size_t prefix = kMagicLen + 2 + size_t(len_bytes);
  if (size < prefix) throw Error(where, "truncated .npy header");
  size_t header_len = read_le(p + kMagicLen + 2, len_bytes);
  if (header_len > kMaxHeaderBytes)
    throw Error(where, "bad .npy header: it declares " + std::to_string(header_len) +
                           " bytes, over the limit of " + std::to_string(kMaxHeaderBytes));
  if (size < prefix + header_len)
    throw Error(where, "truncated .npy header: it declares " + std::to_string(header_len) +
                           " bytes, the file has " + std::to_string(size - prefix));
  std::string_view header(reinterpret_cast<const char*>(p + prefix), header_len);
  // Version 1.0/2.0 headers are latin-1, 3.0 utf-8; the keys and values we accept are ASCII.
  HeaderParser::Fields f = HeaderParser(header, where).parse();
  if (!f.descr || !f.fortran_order || !f.shape)
    throw Error(where, "bad .npy header: it must have 'descr', 'fortran_order' and 'shape'");

  NpyArray a;
  a.descr = *f.descr;
  a.fortran_order = *f.fortran_order;
  a.shape = *f.shape;
  if (a.descr.size() >= 2 && a.descr[1] == 'O')
    throw Error(where, "object arrays (dtype " + a.descr + ", pickled) are not supported");
  size_t item = a.item_size();
  if (item == 0) throw Error(where, "unsupported dtype '" + a.descr + "'");
  size_t count = 1;
  for (size_t d : a.shape) {
    if (d != 0 && count > SIZE_MAX / d / item) throw Error(where, "array shape overflows");
    count *= d;
  }
  data_bytes = count * item;
  size_t available = size - prefix - header_len;
  if (available < data_bytes)
    throw Error(where, "truncated .npy data: shape " + shape_repr(a.shape) + " of " + a.descr +
                           " needs " + std::to_string(data_bytes) + " bytes, found " +
                           std::to_string(available));
  data_offset = prefix + header_len;
  return a;
}

}  // namespace

NpyArray parse_npy(const void* bytes, size_t size, const std::string& where) {
  size_t offset = 0, data_bytes = 0;
  NpyArray a = parse_npy_header(bytes, size, where, offset, data_bytes);
  const auto* data = static_cast<const uint8_t*>(bytes) + offset;
  a.data.assign(data, data + data_bytes);
  return a;
}

NpyArray parse_npy(std::vector<uint8_t>&& bytes, const std::string& where) {
  size_t offset = 0, data_bytes = 0;
  NpyArray a = parse_npy_header(bytes.data(), bytes.size(), where, offset, data_bytes);
  // The data moves down over the header inside the same buffer: no second allocation (whose
  // fresh pages cost more than the copy) for the megabytes of a forecast.
  bytes.erase(bytes.begin(), bytes.begin() + ptrdiff_t(offset));
  bytes.resize(data_bytes);
  a.data = std::move(bytes);
  return a;
}

std::vector<uint8_t> serialize_npy(const NpyArray& array) {
  size_t item = array.item_size();
  if (item == 0) throw Error("serialize_npy", "unsupported dtype '" + array.descr + "'");
  if (array.data.size() != array.element_count() * item)
    throw Error("serialize_npy", "data holds " + std::to_string(array.data.size()) +
                                     " bytes, shape " + shape_repr(array.shape) + " of " +
                                     array.descr + " needs " +
                                     std::to_string(array.element_count() * item));
  // Keys sorted, each "'key': repr(value), ", as numpy's _write_array_header does.
  std::string header = "{'descr': '" + array.descr +
                       "', 'fortran_order': " + (array.fortran_order ? "True" : "False") +
                       ", 'shape': " + shape_repr(array.shape) + ", }";
  if (!array.shape.empty()) {
    size_t growth = array.fortran_order ? array.shape.back() : array.shape.front();
    size_t digits = std::to_string(growth).size();
    if (digits < kGrowthAxisMaxDigits) header.append(kGrowthAxisMaxDigits - digits, ' ');
  }
  int major = is_latin1(header) ? 1 : 3;
  size_t hlen = header.size() + 1;  // + '\n'
  size_t len_bytes = 2;
  size_t pad = kArrayAlign - (kMagicLen + 2 + len_bytes + hlen) % kArrayAlign;
  if (hlen + pad > 65535) {
    major = major == 3 ? 3 : 2;
    len_bytes = 4;
    pad = kArrayAlign - (kMagicLen + 2 + len_bytes + hlen) % kArrayAlign;
  } else if (major == 3) {
    len_bytes = 4;
    pad = kArrayAlign - (kMagicLen + 2 + len_bytes + hlen) % kArrayAlign;
  }
  if (pad == kArrayAlign) pad = 0;
  header.append(pad, ' ');
  header += '\n';

  std::string prefix(kMagic, kMagicLen);
  prefix += char(major);
  prefix += char(0);
  uint32_t total = uint32_t(header.size());
  for (size_t i = 0; i < len_bytes; ++i) prefix += char(uint8_t(total >> (8 * i)));
  prefix += header;
  std::vector<uint8_t> out(prefix.begin(), prefix.end());
  out.reserve(prefix.size() + array.data.size());
  out.insert(out.end(), array.data.begin(), array.data.end());
  return out;
}

NpyArray read_npy(const std::filesystem::path& path) {
  std::string bytes = read_file(path, kMaxArrayBytes, "arrays (.npy and .npz)");
  return parse_npy(bytes.data(), bytes.size(), path.string());
}

void write_npy(const std::filesystem::path& path, const NpyArray& array) {
  std::vector<uint8_t> bytes = serialize_npy(array);
  write_file_atomic(path, bytes.data(), bytes.size());
}

NpyArray make_u8_array(std::vector<size_t> shape, std::vector<uint8_t> values) {
  NpyArray a;
  a.descr = "|u1";
  a.shape = std::move(shape);
  if (values.size() != a.element_count())
    throw Error("make_u8_array",
                std::to_string(values.size()) + " values do not fill shape " + shape_repr(a.shape));
  a.data = std::move(values);
  return a;
}

}  // namespace occ
