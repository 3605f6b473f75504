// Boost.Beast behind server.h. All socket work runs on the one thread in Server::run(); the
// render thread reaches a connection only through ClientLink, whose calls are posted there.
#include "studio/server.h"

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <deque>
#include <fstream>
#include <iterator>
#include <sstream>
#include <utility>

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

#include "scenes/error.h"

namespace occ::studio {
namespace {

namespace net = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = net::ip::tcp;

constexpr auto kHttpTimeout = std::chrono::seconds(30);
constexpr unsigned kMaxHeaderBytes = 8 * 1024;
constexpr size_t kMaxQueuedTexts = 256;

class WsConnection;

struct Shared {
  net::io_context io{1};
  AccessPolicy policy;
  std::string page;
  HandlerFactory factory;
  std::shared_ptr<DownloadRegistry> downloads;
  int max_clients = 64;
  std::atomic<int> clients{0};
  std::atomic<int> next_id{1};
  std::mutex open_mutex;
  std::vector<std::weak_ptr<WsConnection>> open;  // for stop()
  Shared(AccessPolicy p) : policy(std::move(p)) {}
};

http::response<http::string_body> text_response(const http::request<http::string_body>& req,
                                                http::status status, std::string body,
                                                const char* type = "text/plain; charset=utf-8") {
  http::response<http::string_body> res{status, req.version()};
  res.set(http::field::server, "occ-studio");
  res.set(http::field::content_type, type);
  res.set(http::field::cache_control, "no-store");
  res.keep_alive(req.keep_alive());
  res.body() = std::move(body);
  res.prepare_payload();
  return res;
}

// One WebSocket connection.
class WsConnection : public ClientLink, public std::enable_shared_from_this<WsConnection> {
 public:
  WsConnection(Shared& shared, tcp::socket socket)
      : shared_(shared), ws_(std::move(socket)), id_(shared.next_id++) {}

  void start(http::request<http::string_body> req) {
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    ws_.read_message_max(kMaxClientMessageBytes);
    ws_.set_option(websocket::stream_base::decorator(
        [](websocket::response_type& res) { res.set(http::field::server, "occ-studio"); }));
    ws_.async_accept(req, [self = shared_from_this()](beast::error_code ec) {
      if (ec) return self->finish();
      self->handler_ = self->shared_.factory(self);
      self->read();
    });
  }

  // ClientLink
  void send_frame(std::shared_ptr<const std::string> image) override {
    frame_pending_ = true;
    net::post(ws_.get_executor(), [self = shared_from_this(), image = std::move(image)]() {
      if (self->closed_) return;
      self->queued_frame_ = image;
      self->write_next();
    });
  }
  void send_text(std::string json) override {
    net::post(ws_.get_executor(), [self = shared_from_this(), json = std::move(json)]() mutable {
      if (self->closed_) return;
      if (self->texts_.size() >= kMaxQueuedTexts) return self->close_now();
      self->texts_.push_back(std::make_shared<std::string>(std::move(json)));
      self->write_next();
    });
  }
  bool frame_pending() const override { return frame_pending_; }
  void close() override {
    net::post(ws_.get_executor(), [self = shared_from_this()]() { self->close_now(); });
  }
  int id() const override { return id_; }

 private:
  void read() {
    ws_.async_read(buffer_, [self = shared_from_this()](beast::error_code ec, size_t) {
      if (ec) return self->finish();
      if (!self->ws_.got_text()) return self->reject("binary messages are not accepted");
      const std::string message = beast::buffers_to_string(self->buffer_.data());
      self->buffer_.consume(self->buffer_.size());
      try {
        const InputEvent event = parse_client_message(message);
        if (self->handler_) self->handler_->on_event(event);
      } catch (const Error& e) {
        return self->reject(e.what());
      }
      self->read();
    });
  }

  // A protocol violation: say why, then close with "policy violation".
  void reject(const std::string& why) {
    std::fprintf(stderr, "studio: closing connection %d: %s\n", id_, why.c_str());
    if (closed_) return;
    closed_ = true;
    ws_.async_close(websocket::close_reason(websocket::close_code::policy_error),
                    [self = shared_from_this()](beast::error_code) { self->finish(); });
  }

  void close_now() {
    if (closed_) return;
    closed_ = true;
    beast::error_code ec;
    beast::get_lowest_layer(ws_).socket().shutdown(tcp::socket::shutdown_both, ec);
    beast::get_lowest_layer(ws_).socket().close(ec);
    finish();
  }

  void write_next() {
    if (writing_ || closed_) return;
    if (!texts_.empty()) {
      auto text = texts_.front();
      texts_.pop_front();
      writing_ = true;
      ws_.text(true);
      ws_.async_write(net::buffer(*text),
                      [self = shared_from_this(), text](beast::error_code ec, size_t) {
                        self->writing_ = false;
                        if (ec) return self->finish();
                        self->write_next();
                      });
      return;
    }
    if (queued_frame_) {
      auto frame = std::move(queued_frame_);
      queued_frame_.reset();
      writing_ = true;
      ws_.binary(true);
      ws_.async_write(net::buffer(*frame),
                      [self = shared_from_this(), frame](beast::error_code ec, size_t) {
                        self->writing_ = false;
                        if (ec) return self->finish();
                        if (!self->queued_frame_) {
                          self->frame_pending_ = false;
                          if (self->handler_) self->handler_->on_frame_sent();
                        }
                        self->write_next();
                      });
    }
  }

  void finish() {
    closed_ = true;
    if (finished_) return;
    finished_ = true;
    --shared_.clients;
    frame_pending_ = false;
    if (handler_) handler_->on_close();
    handler_.reset();
  }

  Shared& shared_;
  websocket::stream<beast::tcp_stream> ws_;
  const int id_;
  beast::flat_buffer buffer_;
  std::shared_ptr<ClientHandler> handler_;
  std::deque<std::shared_ptr<std::string>> texts_;
  std::shared_ptr<const std::string> queued_frame_;
  std::atomic<bool> frame_pending_{false};
  bool writing_ = false, closed_ = false, finished_ = false;

 public:
  void shutdown_from_stop() { close_now(); }
};

// One HTTP connection: requests until it upgrades or closes.
class HttpConnection : public std::enable_shared_from_this<HttpConnection> {
 public:
  HttpConnection(Shared& shared, tcp::socket socket)
      : shared_(shared), stream_(std::move(socket)) {}

  void read() {
    parser_.emplace();
    parser_->header_limit(kMaxHeaderBytes);
    parser_->body_limit(1024);
    stream_.expires_after(kHttpTimeout);
    http::async_read(stream_, buffer_, *parser_,
                     [self = shared_from_this()](beast::error_code ec, size_t) {
                       if (ec) return self->close();
                       self->handle(self->parser_->release());
                     });
  }

 private:
  void handle(http::request<http::string_body> req) {
    const std::string target(req.target());
    const std::string host(req[http::field::host]);
    const std::string origin(req[http::field::origin]);
    const std::string cookie(req[http::field::cookie]);
    const AccessRequest ar{target, host, origin, cookie};
    const std::string_view path = target_path(target);

    if (websocket::is_upgrade(req)) {
      if (path != "/ws")
        return respond(text_response(req, http::status::not_found, "no such path\n"));
      const AccessDecision d = shared_.policy.check_websocket(ar);
      if (!d.allowed) {
        std::fprintf(stderr, "studio: refused a WebSocket: %s\n", d.reason.c_str());
        return respond(text_response(req, http::status::forbidden, d.reason + "\n"));
      }
      if (shared_.clients.load() >= shared_.max_clients)
        return respond(
            text_response(req, http::status::service_unavailable, "too many connections\n"));
      ++shared_.clients;
      stream_.expires_never();
      auto ws = std::make_shared<WsConnection>(shared_, stream_.release_socket());
      {
        std::lock_guard<std::mutex> lock(shared_.open_mutex);
        auto& open = shared_.open;
        open.erase(std::remove_if(open.begin(), open.end(), [](auto& w) { return w.expired(); }),
                   open.end());
        open.push_back(ws);
      }
      ws->start(std::move(req));
      return;
    }
    if (req.method() != http::verb::get && req.method() != http::verb::head)
      return respond(text_response(req, http::status::method_not_allowed, "GET only\n"));
    if (path == "/favicon.ico")
      return respond(text_response(req, http::status::not_found, "no icon\n"));
    const AccessDecision d = shared_.policy.check_http(ar);
    if (!d.allowed) return respond(text_response(req, http::status::forbidden, d.reason + "\n"));

    if (path == "/") {
      auto res = text_response(req, http::status::ok, shared_.page, "text/html; charset=utf-8");
      if (d.set_cookie) res.set(http::field::set_cookie, shared_.policy.set_cookie_header());
      // The page loads nothing from elsewhere; keep it that way.
      res.set("Content-Security-Policy",
              "default-src 'self'; script-src 'unsafe-inline'; style-src 'unsafe-inline'; "
              "img-src 'self' blob:; connect-src 'self'");
      res.set("X-Frame-Options", "DENY");
      return respond(std::move(res));
    }
    const std::string_view prefix = "/download/";
    if (path.substr(0, prefix.size()) == prefix) {
      const auto entry = shared_.downloads->find(std::string(path.substr(prefix.size())));
      if (!entry) return respond(text_response(req, http::status::not_found, "no such export\n"));
      std::ifstream in(entry->path, std::ios::binary);
      if (!in)
        return respond(text_response(req, http::status::gone, "the export is no longer on disk\n"));
      std::string body((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      auto res = text_response(req, http::status::ok, std::move(body), entry->content_type.c_str());
      res.set(http::field::content_disposition, "attachment; filename=\"" + entry->filename + "\"");
      return respond(std::move(res));
    }
    respond(text_response(req, http::status::not_found, "no such path\n"));
  }

  void respond(http::response<http::string_body> res) {
    auto sp = std::make_shared<http::response<http::string_body>>(std::move(res));
    const bool keep = sp->keep_alive();
    http::async_write(stream_, *sp,
                      [self = shared_from_this(), sp, keep](beast::error_code ec, size_t) {
                        if (ec || !keep) return self->close();
                        self->read();
                      });
  }

  void close() {
    beast::error_code ec;
    stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
    stream_.close();
  }

  Shared& shared_;
  beast::tcp_stream stream_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
};

}  // namespace

std::string DownloadRegistry::add(Entry entry) {
  std::lock_guard<std::mutex> lock(mutex_);
  entries_.push_back(std::move(entry));
  return "/download/" + std::to_string(entries_.size());
}

std::optional<DownloadRegistry::Entry> DownloadRegistry::find(const std::string& id) const {
  if (id.empty() || id.size() > 9 || id.find_first_not_of("0123456789") != std::string::npos)
    return std::nullopt;
  const size_t n = std::stoul(id);
  std::lock_guard<std::mutex> lock(mutex_);
  if (n == 0 || n > entries_.size()) return std::nullopt;
  return entries_[n - 1];
}

struct Server::Impl {
  Shared shared;
  tcp::acceptor acceptor;
  Impl(AccessPolicy policy) : shared(std::move(policy)), acceptor(shared.io) {}

  void accept() {
    acceptor.async_accept(net::make_strand(shared.io), [this](beast::error_code ec, tcp::socket s) {
      if (ec) {
        if (ec == net::error::operation_aborted) return;
      } else {
        std::make_shared<HttpConnection>(shared, std::move(s))->read();
      }
      accept();
    });
  }
};

Server::Server(const ServerOptions& options, AccessPolicy policy, std::string page,
               HandlerFactory factory, std::shared_ptr<DownloadRegistry> downloads)
    : impl_(std::make_unique<Impl>(std::move(policy))) {
  Shared& s = impl_->shared;
  s.page = std::move(page);
  s.factory = std::move(factory);
  s.downloads = downloads ? std::move(downloads) : std::make_shared<DownloadRegistry>();
  s.max_clients = options.max_clients;
  const std::string where = "studio server";
  if (options.port < 0 || options.port > 65535)
    throw Error(where, "port " + std::to_string(options.port) + " is out of range 0..65535");
  beast::error_code ec;
  const auto address = net::ip::make_address(options.host, ec);
  if (ec) throw Error(where, "'" + options.host + "' is not an IP address (" + ec.message() + ")");
  const tcp::endpoint endpoint(address, static_cast<unsigned short>(options.port));
  auto& a = impl_->acceptor;
  a.open(endpoint.protocol(), ec);
  if (!ec) a.set_option(net::socket_base::reuse_address(true), ec);
  if (!ec) a.bind(endpoint, ec);
  if (!ec) a.listen(net::socket_base::max_listen_connections, ec);
  if (ec)
    throw Error(where, "cannot listen on " + options.host + ":" + std::to_string(options.port) +
                           ": " + ec.message());
  impl_->accept();
}

Server::~Server() = default;

int Server::port() const {
  return impl_->acceptor.local_endpoint().port();
}

int Server::open_clients() const {
  return impl_->shared.clients.load();
}

void Server::run() {
  impl_->shared.io.run();
}

void Server::stop() {
  net::post(impl_->shared.io, [this]() {
    beast::error_code ec;
    impl_->acceptor.close(ec);
    std::vector<std::weak_ptr<WsConnection>> open;
    {
      std::lock_guard<std::mutex> lock(impl_->shared.open_mutex);
      open.swap(impl_->shared.open);
    }
    for (auto& w : open)
      if (auto c = w.lock()) c->shutdown_from_stop();
    impl_->shared.io.stop();
  });
}

}  // namespace occ::studio
