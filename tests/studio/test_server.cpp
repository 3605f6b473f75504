// The studio's server over loopback, with a stand-in for the studio behind it: the access rules
// on real requests, message limits, 20 clients at once, and a client that stops reading.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

#include "studio/server.h"

namespace occ::studio {
namespace {

namespace net = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = net::ip::tcp;
using namespace std::chrono_literals;

const std::string kToken = "00112233445566778899aabbccddeeff";
const std::string kCookie = "occ_studio_token=" + kToken;

// Sends a frame on connect and one per event: "frame <n>", and counts what it saw.
struct EchoHandler : ClientHandler {
  explicit EchoHandler(std::shared_ptr<ClientLink> l) : link(std::move(l)) {
    link->send_frame(std::make_shared<const std::string>("frame 0"));
  }
  void on_event(const InputEvent&) override {
    const int n = ++events;
    link->send_text("{\"t\":\"state\",\"n\":" + std::to_string(n) + "}");
    link->send_frame(std::make_shared<const std::string>("frame " + std::to_string(n)));
  }
  void on_frame_sent() override { ++sent; }
  void on_close() override { closed = true; }
  std::shared_ptr<ClientLink> link;
  std::atomic<int> events{0}, sent{0};
  std::atomic<bool> closed{false};
};

class ServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ServerOptions o;
    o.port = 0;
    server = std::make_unique<Server>(
        o, AccessPolicy(kToken, "127.0.0.1"), "<!doctype html><canvas></canvas>",
        [this](std::shared_ptr<ClientLink> link) {
          auto h = std::make_shared<EchoHandler>(std::move(link));
          std::lock_guard<std::mutex> lock(mutex);
          handlers.push_back(h);
          return h;
        },
        downloads);
    thread = std::thread([this] { server->run(); });
  }
  void TearDown() override {
    server->stop();
    thread.join();
  }

  std::string host() const { return "127.0.0.1:" + std::to_string(server->port()); }

  http::response<http::string_body> get(const std::string& target, const std::string& cookie = "",
                                        const std::string& host_header = "") {
    net::io_context io;
    tcp::socket s(io);
    s.connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), server->port()));
    http::request<http::empty_body> req{http::verb::get, target, 11};
    req.set(http::field::host, host_header.empty() ? host() : host_header);
    if (!cookie.empty()) req.set(http::field::cookie, cookie);
    http::write(s, req);
    beast::flat_buffer b;
    http::response<http::string_body> res;
    http::read(s, b, res);
    return res;
  }

  struct Client {
    net::io_context io;
    websocket::stream<tcp::socket> ws{io};
  };
  // Throws beast::system_error when the handshake is refused.
  std::unique_ptr<Client> connect(const std::string& cookie = kCookie,
                                  const std::string& origin = "") {
    auto c = std::make_unique<Client>();
    c->ws.next_layer().connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), server->port()));
    const std::string o = origin.empty() ? "http://" + host() : origin;
    c->ws.set_option(websocket::stream_base::decorator([cookie, o](websocket::request_type& r) {
      if (!cookie.empty()) r.set(http::field::cookie, cookie);
      if (o != "none") r.set(http::field::origin, o);
    }));
    c->ws.handshake(host(), "/ws");
    return c;
  }
  static std::string read(Client& c) {
    beast::flat_buffer b;
    c.ws.read(b);
    return beast::buffers_to_string(b.data());
  }

  std::shared_ptr<DownloadRegistry> downloads = std::make_shared<DownloadRegistry>();
  std::unique_ptr<Server> server;
  std::thread thread;
  std::mutex mutex;
  std::vector<std::shared_ptr<EchoHandler>> handlers;
};

TEST_F(ServerTest, ThePageNeedsTheToken) {
  EXPECT_EQ(get("/").result(), http::status::forbidden);
  EXPECT_EQ(get("/?token=wrong").result(), http::status::forbidden);
  EXPECT_EQ(get("/", "occ_studio_token=wrong").result(), http::status::forbidden);
  const auto ok = get("/?token=" + kToken);
  EXPECT_EQ(ok.result(), http::status::ok);
  EXPECT_NE(ok.body().find("<canvas"), std::string::npos);
  EXPECT_NE(std::string(ok[http::field::set_cookie]).find(kCookie), std::string::npos);
  EXPECT_EQ(get("/", kCookie).result(), http::status::ok);
  // DNS rebinding: a foreign Host is refused even with the token.
  EXPECT_EQ(get("/?token=" + kToken, "", "evil.example:80").result(), http::status::forbidden);
}

TEST_F(ServerTest, DownloadsOnlyServeTheStudiosFiles) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("occ_studio_dl_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "a.png") << "PNGDATA";
  const std::string url = downloads->add({dir / "a.png", "view.png", "image/png"});
  EXPECT_EQ(get(url).result(), http::status::forbidden);  // no token
  const auto res = get(url, kCookie);
  EXPECT_EQ(res.result(), http::status::ok);
  EXPECT_EQ(res.body(), "PNGDATA");
  EXPECT_NE(std::string(res[http::field::content_disposition]).find("view.png"), std::string::npos);
  for (const char* bad : {"/download/2", "/download/0", "/download/../../etc/passwd",
                          "/download/1a", "/download/", "/etc/passwd"})
    EXPECT_EQ(get(bad, kCookie).result(), http::status::not_found) << bad;
  std::filesystem::remove_all(dir);
}

TEST_F(ServerTest, WebSocketNeedsTokenAndOrigin) {
  EXPECT_THROW(connect(""), beast::system_error);
  EXPECT_THROW(connect("occ_studio_token=wrong"), beast::system_error);
  EXPECT_THROW(connect(kCookie, "http://evil.example"), beast::system_error);
  EXPECT_THROW(connect(kCookie, "none"), beast::system_error);
  auto c = connect();
  EXPECT_EQ(read(*c), "frame 0");
}

TEST_F(ServerTest, MalformedMessagesCloseTheConnection) {
  for (const std::string bad : {std::string("not json"), std::string(R"({"t":"explode"})"),
                                std::string(kMaxClientMessageBytes + 10, 'x')}) {
    auto c = connect();
    EXPECT_EQ(read(*c), "frame 0");
    c->ws.text(true);
    beast::error_code ec;
    c->ws.write(net::buffer(bad), ec);
    beast::flat_buffer b;
    c->ws.read(b, ec);  // the server's close frame
    EXPECT_TRUE(ec == websocket::error::closed || ec) << bad.substr(0, 20);
    if (ec == websocket::error::closed) {
      // Beast refuses the oversized one itself (1009 "too big"); the studio closes the others
      // as policy violations (1008).
      EXPECT_EQ(c->ws.reason().code, bad.size() > kMaxClientMessageBytes
                                         ? websocket::close_code::too_big
                                         : websocket::close_code::policy_error);
    }
  }
  // The server goes on serving.
  auto ok = connect();
  EXPECT_EQ(read(*ok), "frame 0");
}

TEST_F(ServerTest, BinaryMessagesCloseTheConnection) {
  auto c = connect();
  EXPECT_EQ(read(*c), "frame 0");
  c->ws.binary(true);
  c->ws.write(net::buffer(std::string("\x01\x02")));
  beast::flat_buffer b;
  beast::error_code ec;
  c->ws.read(b, ec);
  EXPECT_EQ(ec, websocket::error::closed);
}

TEST_F(ServerTest, TwentyClientsAtOnceEachWithItsOwnState) {
  constexpr int kClients = 20;
  std::vector<std::thread> threads;
  std::atomic<int> ok{0};
  for (int i = 0; i < kClients; ++i)
    threads.emplace_back([&, i] {
      auto c = connect();
      if (read(*c) != "frame 0") return;
      c->ws.text(true);
      // Client i sends i + 1 events and must see exactly its own count come back.
      std::string last;
      for (int k = 0; k <= i; ++k)
        c->ws.write(net::buffer(std::string(R"({"t":"move","x":1,"y":2})")));
      while (last != "frame " + std::to_string(i + 1)) last = read(*c);
      ok++;
      c->ws.close(websocket::close_code::normal);
    });
  for (auto& t : threads) t.join();
  EXPECT_EQ(ok.load(), kClients);
  std::lock_guard<std::mutex> lock(mutex);
  EXPECT_EQ(int(handlers.size()), kClients);
}

TEST_F(ServerTest, AClientThatStopsReadingStallsNobody) {
  auto slow = connect();  // never reads again
  auto fast = connect();
  EXPECT_EQ(read(*fast), "frame 0");
  std::shared_ptr<EchoHandler> slow_handler;
  {
    std::lock_guard<std::mutex> lock(mutex);
    ASSERT_EQ(handlers.size(), 2u);
    slow_handler = handlers[0];
  }
  // 1 MB frames every millisecond for 400 ms: loopback's socket buffers (a few tens of MB) fill
  // within a few dozen frames; from then on each frame replaces the queued one, and no call blocks.
  const auto big = std::make_shared<const std::string>(1 << 20, 'j');
  double worst_ms = 0;
  for (int i = 0; i < 400; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    slow_handler->link->send_frame(big);
    worst_ms = std::max(worst_ms, std::chrono::duration<double, std::milli>(
                                      std::chrono::steady_clock::now() - t0)
                                      .count());
    std::this_thread::sleep_for(1ms);
  }
  EXPECT_LT(worst_ms, 50.0);
  std::this_thread::sleep_for(200ms);
  EXPECT_TRUE(slow_handler->link->frame_pending());
  EXPECT_LT(slow_handler->sent.load(), 200);  // most were dropped, not written

  // The other client still gets its frames promptly.
  fast->ws.text(true);
  const auto t1 = std::chrono::steady_clock::now();
  fast->ws.write(net::buffer(std::string(R"({"t":"move","x":1,"y":2})")));
  std::string m;
  while (m != "frame 1") m = read(*fast);
  const double reply_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t1).count();
  EXPECT_LT(reply_ms, 1000.0);
}

TEST_F(ServerTest, BindingABadAddressFails) {
  ServerOptions o;
  o.host = "not-an-ip";
  EXPECT_THROW(Server(o, AccessPolicy(kToken, o.host), "", nullptr, nullptr), std::exception);
  ServerOptions taken;
  taken.port = server->port();
  EXPECT_THROW(Server(taken, AccessPolicy(kToken, "127.0.0.1"), "", nullptr, nullptr),
               std::exception);
}

}  // namespace
}  // namespace occ::studio
