// Who may use the studio (the Jupyter model): every request carries the token, in the URL's
// `token` query parameter (the printed link) or, after the page was opened with it, in a cookie;
// the WebSocket must also come from the studio's own page (its Origin names the host the browser
// used); and the Host header must be a loopback name or the address the studio was bound to, so
// a DNS-rebinding page cannot reach a loopback studio. Pure functions of the request's headers,
// so they are tested without a network.
#pragma once

#include <string>
#include <string_view>

namespace occ::studio {

struct AccessRequest {
  std::string_view target;  // "/?token=...", "/ws", "/download/3?token=..."
  std::string_view host;    // Host header
  std::string_view origin;  // Origin header (WebSocket upgrades; empty when absent)
  std::string_view cookie;  // Cookie header (empty when absent)
};

struct AccessDecision {
  bool allowed = false;
  bool set_cookie = false;  // the token came in the URL: give the browser the cookie
  std::string reason;       // why not, for the 403 body and the log
};

class AccessPolicy {
 public:
  // `bind_host` is the --host value: besides loopback names, the Host header may name it.
  AccessPolicy(std::string token, std::string bind_host);

  const std::string& token() const { return token_; }
  // The cookie's name carries no port: an ssh -L tunnel may map the port to another.
  static constexpr const char* kCookieName = "occ_studio_token";
  // "occ_studio_token=<token>; Path=/; HttpOnly; SameSite=Strict"
  std::string set_cookie_header() const;

  AccessDecision check_http(const AccessRequest& r) const;
  // check_http plus the Origin rule: present, http://<Host> exactly.
  AccessDecision check_websocket(const AccessRequest& r) const;

 private:
  bool host_allowed(std::string_view host) const;
  std::string token_;
  std::string bind_host_;
};

// The path of a request target without its query ("/download/3?token=x" -> "/download/3").
std::string_view target_path(std::string_view target);
// The value of query parameter `name`, or empty when absent (no percent-decoding: tokens are hex).
std::string_view query_parameter(std::string_view target, std::string_view name);
// The value of cookie `name` in a Cookie header, or empty.
std::string_view cookie_value(std::string_view cookie_header, std::string_view name);
// Loopback host names and addresses: localhost, 127.x.y.z, ::1.
bool is_loopback_host(std::string_view host);

}  // namespace occ::studio
