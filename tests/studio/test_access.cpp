// The access rules (token in URL or cookie, Host, Origin) as pure functions of headers.
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "studio/access.h"
#include "studio/token.h"

namespace occ::studio {
namespace {

const std::string kToken = "0123456789abcdef0123456789abcdef";

TEST(StudioToken, Is128RandomBitsInHex) {
  std::set<std::string> seen;
  for (int i = 0; i < 64; ++i) {
    const std::string t = random_token();
    ASSERT_EQ(t.size(), 32u);
    EXPECT_EQ(t.find_first_not_of("0123456789abcdef"), std::string::npos);
    seen.insert(t);
  }
  EXPECT_EQ(seen.size(), 64u);
  EXPECT_TRUE(tokens_equal(kToken, kToken));
  EXPECT_FALSE(tokens_equal(kToken, kToken.substr(1)));
  EXPECT_FALSE(tokens_equal(kToken, "1123456789abcdef0123456789abcdef"));
}

TEST(StudioAccess, TokenInTheUrlSetsTheCookie) {
  const AccessPolicy p(kToken, "127.0.0.1");
  const auto d = p.check_http({"/?token=" + kToken, "127.0.0.1:8000", "", ""});
  EXPECT_TRUE(d.allowed);
  EXPECT_TRUE(d.set_cookie);
  EXPECT_NE(p.set_cookie_header().find("HttpOnly"), std::string::npos);
  EXPECT_NE(p.set_cookie_header().find("SameSite=Strict"), std::string::npos);
}

TEST(StudioAccess, CookieIsEnoughAfterwards) {
  const AccessPolicy p(kToken, "127.0.0.1");
  const std::string cookie = "other=1; occ_studio_token=" + kToken + "; x=y";
  const auto d = p.check_http({"/download/1", "localhost:9999", "", cookie});
  EXPECT_TRUE(d.allowed);
  EXPECT_FALSE(d.set_cookie);
}

TEST(StudioAccess, MissingOrWrongTokenIsRefused) {
  const AccessPolicy p(kToken, "127.0.0.1");
  EXPECT_FALSE(p.check_http({"/", "127.0.0.1:1", "", ""}).allowed);
  EXPECT_FALSE(p.check_http({"/?token=", "127.0.0.1:1", "", ""}).allowed);
  EXPECT_FALSE(p.check_http({"/?token=abc", "127.0.0.1:1", "", ""}).allowed);
  EXPECT_FALSE(
      p.check_http({"/?token=" + kToken.substr(0, 31) + "0", "127.0.0.1:1", "", ""}).allowed);
  EXPECT_FALSE(p.check_http({"/", "127.0.0.1:1", "", "occ_studio_token=nope"}).allowed);
  // A wrong URL token is not rescued by a right cookie: the URL is what the user typed.
  EXPECT_FALSE(
      p.check_http({"/?token=bad", "127.0.0.1:1", "", "occ_studio_token=" + kToken}).allowed);
}

TEST(StudioAccess, ForeignHostIsRefused) {
  // DNS rebinding: evil.example resolving to 127.0.0.1 sends Host: evil.example.
  const AccessPolicy p(kToken, "127.0.0.1");
  EXPECT_FALSE(p.check_http({"/?token=" + kToken, "evil.example:8000", "", ""}).allowed);
  EXPECT_FALSE(p.check_http({"/?token=" + kToken, "", "", ""}).allowed);
  EXPECT_TRUE(p.check_http({"/?token=" + kToken, "[::1]:8000", "", ""}).allowed);
  // Bound to a LAN address: that address is allowed too.
  const AccessPolicy lan(kToken, "192.168.1.5");
  EXPECT_TRUE(lan.check_http({"/?token=" + kToken, "192.168.1.5:8000", "", ""}).allowed);
  EXPECT_FALSE(lan.check_http({"/?token=" + kToken, "192.168.1.6:8000", "", ""}).allowed);
}

TEST(StudioAccess, WebSocketNeedsTheStudiosOrigin) {
  const AccessPolicy p(kToken, "127.0.0.1");
  const std::string cookie = "occ_studio_token=" + kToken;
  EXPECT_TRUE(
      p.check_websocket({"/ws", "127.0.0.1:8000", "http://127.0.0.1:8000", cookie}).allowed);
  // Through ssh -L the browser names the tunnel's port: Origin and Host agree on it.
  EXPECT_TRUE(
      p.check_websocket({"/ws", "localhost:8888", "http://localhost:8888", cookie}).allowed);
  EXPECT_FALSE(p.check_websocket({"/ws", "127.0.0.1:8000", "", cookie}).allowed);
  EXPECT_FALSE(p.check_websocket({"/ws", "127.0.0.1:8000", "http://evil.example", cookie}).allowed);
  EXPECT_FALSE(
      p.check_websocket({"/ws", "127.0.0.1:8000", "http://127.0.0.1:8001", cookie}).allowed);
  EXPECT_FALSE(p.check_websocket({"/ws", "127.0.0.1:8000", "http://127.0.0.1:8000", ""}).allowed);
}

TEST(StudioAccess, Parsing) {
  EXPECT_EQ(target_path("/download/3?token=x"), "/download/3");
  EXPECT_EQ(query_parameter("/?a=1&token=abc&b=2", "token"), "abc");
  EXPECT_EQ(query_parameter("/?tokens=abc", "token"), "");
  EXPECT_EQ(cookie_value("a=1;  occ_studio_token = t ; b", "occ_studio_token"), "t");
  EXPECT_TRUE(is_loopback_host("127.0.0.1"));
  EXPECT_TRUE(is_loopback_host("127.1.2.3"));
  EXPECT_TRUE(is_loopback_host("localhost"));
  EXPECT_TRUE(is_loopback_host("::1"));
  EXPECT_FALSE(is_loopback_host("0.0.0.0"));
  EXPECT_FALSE(is_loopback_host("127.0.0.1.evil.example"));
  EXPECT_FALSE(is_loopback_host("10.0.0.1"));
}

}  // namespace
}  // namespace occ::studio
