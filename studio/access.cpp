#include "studio/access.h"

#include <utility>

#include "studio/token.h"

namespace occ::studio {
namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

// "host:port" / "[v6]:port" / "host" -> the host part (brackets removed).
std::string_view host_name(std::string_view host) {
  if (!host.empty() && host.front() == '[') {
    const size_t close = host.find(']');
    if (close == std::string_view::npos) return {};
    return host.substr(1, close - 1);
  }
  const size_t colon = host.rfind(':');
  return colon == std::string_view::npos ? host : host.substr(0, colon);
}

}  // namespace

std::string_view target_path(std::string_view target) {
  const size_t q = target.find('?');
  return q == std::string_view::npos ? target : target.substr(0, q);
}

std::string_view query_parameter(std::string_view target, std::string_view name) {
  const size_t q = target.find('?');
  if (q == std::string_view::npos) return {};
  std::string_view query = target.substr(q + 1);
  while (!query.empty()) {
    const size_t amp = query.find('&');
    const std::string_view pair = query.substr(0, amp);
    const size_t eq = pair.find('=');
    if (eq != std::string_view::npos && pair.substr(0, eq) == name) return pair.substr(eq + 1);
    if (amp == std::string_view::npos) break;
    query.remove_prefix(amp + 1);
  }
  return {};
}

std::string_view cookie_value(std::string_view header, std::string_view name) {
  while (!header.empty()) {
    const size_t semi = header.find(';');
    const std::string_view pair = trim(header.substr(0, semi));
    const size_t eq = pair.find('=');
    if (eq != std::string_view::npos && trim(pair.substr(0, eq)) == name)
      return trim(pair.substr(eq + 1));
    if (semi == std::string_view::npos) break;
    header.remove_prefix(semi + 1);
  }
  return {};
}

bool is_loopback_host(std::string_view host) {
  if (host == "localhost" || host == "::1") return true;
  // 127.0.0.0/8, written as a dotted quad.
  if (host.substr(0, 4) != "127.") return false;
  int dots = 0;
  for (char c : host) {
    if (c == '.')
      ++dots;
    else if (c < '0' || c > '9')
      return false;
  }
  return dots == 3;
}

AccessPolicy::AccessPolicy(std::string token, std::string bind_host)
    : token_(std::move(token)), bind_host_(std::move(bind_host)) {}

std::string AccessPolicy::set_cookie_header() const {
  return std::string(kCookieName) + "=" + token_ + "; Path=/; HttpOnly; SameSite=Strict";
}

bool AccessPolicy::host_allowed(std::string_view host) const {
  const std::string_view name = host_name(trim(host));
  if (name.empty()) return false;
  if (is_loopback_host(name)) return true;
  // Bound to another address: the browser names it (or, for 0.0.0.0, any of the machine's
  // addresses: the token still guards every request).
  return !bind_host_.empty() && !is_loopback_host(bind_host_) &&
         (bind_host_ == "0.0.0.0" || bind_host_ == "::" || name == bind_host_);
}

AccessDecision AccessPolicy::check_http(const AccessRequest& r) const {
  AccessDecision d;
  if (!host_allowed(r.host)) {
    d.reason = "Host '" + std::string(r.host) + "' is not this studio's address";
    return d;
  }
  const std::string_view url_token = query_parameter(r.target, "token");
  if (!url_token.empty()) {
    if (!tokens_equal(url_token, token_)) {
      d.reason = "wrong token";
      return d;
    }
    d.allowed = true;
    d.set_cookie = true;
    return d;
  }
  const std::string_view cookie_token = cookie_value(r.cookie, kCookieName);
  if (cookie_token.empty()) {
    d.reason = "no token (open the link the studio printed)";
    return d;
  }
  if (!tokens_equal(cookie_token, token_)) {
    d.reason = "wrong token";
    return d;
  }
  d.allowed = true;
  return d;
}

AccessDecision AccessPolicy::check_websocket(const AccessRequest& r) const {
  AccessDecision d = check_http(r);
  if (!d.allowed) return d;
  d.set_cookie = false;
  const std::string expected = "http://" + std::string(trim(r.host));
  if (r.origin.empty()) {
    d.allowed = false;
    d.reason = "WebSocket without an Origin";
  } else if (trim(r.origin) != expected) {
    d.allowed = false;
    d.reason = "WebSocket from Origin '" + std::string(r.origin) + "', expected '" + expected + "'";
  }
  return d;
}

}  // namespace occ::studio
