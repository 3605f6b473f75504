// The studio: a server-side Dear ImGui UI over a dataset and its forecasts, drawn offscreen with
// the project's renderer and streamed to browsers (docs/STUDIO.md). One network thread (server.h)
// and one render thread (the caller of run(), which owns the GL contexts); every connection has
// its own view state; nothing is drawn while nobody interacts or plays.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "studio/ask.h"

namespace occ::studio {

class StudioData;

struct StudioOptions {
  std::string host = "127.0.0.1";
  int port = 0;                      // 0 = a free port
  std::filesystem::path export_dir;  // empty = a new folder under the temp dir
  int jpeg_quality = 85;             // 1..100
  bool log_frames = false;           // one line of timings per frame on stderr
  std::string token;                 // empty = a fresh random one (tests pass their own)
  // The world model the Ask window asks (`occ ask` in a child process); nullopt = none.
  std::optional<WorldModelSetup> world_model;
};

class Studio {
 public:
  // Binds the port; throws occ::Error for a bad address, a port in use or a bad option.
  Studio(std::shared_ptr<StudioData> data, StudioOptions options);
  ~Studio();
  Studio(const Studio&) = delete;
  Studio& operator=(const Studio&) = delete;

  // "http://127.0.0.1:PORT/?token=TOKEN" (the bound host; 0.0.0.0 prints the same).
  std::string url() const;
  int port() const;
  const std::filesystem::path& export_dir() const;
  // Serves and renders until stop(); the GL contexts are created on this thread.
  void run();
  // Thread-safe and async-signal-tolerant enough for a signal-watching thread to call.
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace occ::studio
