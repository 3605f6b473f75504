// The studio's access token: 128 random bits as 32 hex digits (the Jupyter model), and a
// comparison that takes the same time wherever the strings differ.
#pragma once

#include <string>
#include <string_view>

namespace occ::studio {

// 16 bytes from the kernel's CSPRNG (getrandom); throws occ::Error when it fails.
std::string random_token();

// Constant-time for equal lengths (a token's length is not secret).
bool tokens_equal(std::string_view a, std::string_view b);

}  // namespace occ::studio
