// The studio's network side: one HTTP + WebSocket port (Boost.Beast, one network thread). GET /
// serves the embedded page, /ws upgrades to the frame stream, /download/<id> serves files the
// studio made (ids from DownloadRegistry, never client paths). Every request passes AccessPolicy.
// Each WebSocket gets its own ClientHandler (its own view state); frames go out through a
// per-connection queue that keeps only the newest unsent frame, so a slow client never stalls
// the others or the renderer.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "studio/access.h"
#include "studio/messages.h"

namespace occ::studio {

// The studio's handle on one connection. Thread-safe; calls after the connection closed are
// ignored.
class ClientLink {
 public:
  virtual ~ClientLink() = default;
  // Queues an encoded frame (a binary message), replacing a queued frame not yet being written.
  virtual void send_frame(std::shared_ptr<const std::string> image) = 0;
  // Queues a JSON text message (state, downloads, errors); too many unsent closes the connection.
  virtual void send_text(std::string json) = 0;
  // True from send_frame() until that frame (or its replacement) has been written.
  virtual bool frame_pending() const = 0;
  virtual void close() = 0;
  virtual int id() const = 0;
};

// What the studio does with one connection. Called on the network thread.
class ClientHandler {
 public:
  virtual ~ClientHandler() = default;
  virtual void on_event(const InputEvent& event) = 0;
  virtual void on_frame_sent() = 0;  // the queued frame went out: the next may be rendered
  virtual void on_close() = 0;
};
using HandlerFactory =
    std::function<std::shared_ptr<ClientHandler>(std::shared_ptr<ClientLink> link)>;

// Files the studio wrote (exports), served by id. Thread-safe.
class DownloadRegistry {
 public:
  struct Entry {
    std::filesystem::path path;
    std::string filename;      // the name the browser saves it as
    std::string content_type;  // "image/png", "video/mp4", ...
  };
  // Returns the URL path "/download/<id>".
  std::string add(Entry entry);
  std::optional<Entry> find(const std::string& id) const;

 private:
  mutable std::mutex mutex_;
  std::vector<Entry> entries_;
};

struct ServerOptions {
  std::string host = "127.0.0.1";
  int port = 0;  // 0 = any free port
  int max_clients = 64;
};

class Server {
 public:
  // Binds and listens; throws occ::Error("studio server", ...) when the address cannot be used.
  Server(const ServerOptions& options, AccessPolicy policy, std::string page,
         HandlerFactory factory, std::shared_ptr<DownloadRegistry> downloads);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  int port() const;
  // Serves until stop(); on the calling thread.
  void run();
  // Thread-safe; run() returns soon after, closing every connection.
  void stop();
  int open_clients() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace occ::studio
