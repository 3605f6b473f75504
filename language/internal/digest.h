// Content fingerprints for the vocabulary's consistency checks (not cryptographic: they catch
// mixed-up files, not tampering).
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>

namespace occ::language::internal {

// FNV-1a, 64 bit, as 16 hex digits.
inline std::string fnv1a64_hex(std::string_view bytes) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

}  // namespace occ::language::internal
