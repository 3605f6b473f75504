#include "studio/studio.h"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstdio>
#include <mutex>
#include <thread>
#include <vector>

#include "render/renderer.h"
#include "scenes/error.h"
#include "studio/access.h"
#include "studio/embedded_page.h"
#include "studio/exports.h"
#include "studio/frame_encoder.h"
#include "studio/internal/session.h"
#include "studio/internal/ui_renderer.h"
#include "studio/server.h"
#include "studio/studio_data.h"
#include "studio/token.h"

namespace occ::studio {

namespace fs = std::filesystem;

struct Studio::Impl {
  std::shared_ptr<StudioData> data;
  StudioOptions options;
  std::string token;
  std::shared_ptr<DownloadRegistry> downloads = std::make_shared<DownloadRegistry>();
  std::unique_ptr<Server> server;

  std::mutex mutex;
  std::condition_variable wake_cv;
  bool woken = false;
  bool stopping = false;
  std::vector<std::shared_ptr<Session>> sessions;

  void wake() {
    {
      std::lock_guard<std::mutex> lock(mutex);
      woken = true;
    }
    wake_cv.notify_one();
  }
};

Studio::Studio(std::shared_ptr<StudioData> data, StudioOptions options)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.data = std::move(data);
  s.options = std::move(options);
  if (s.options.jpeg_quality < 1 || s.options.jpeg_quality > 100)
    throw Error("studio", "JPEG quality must be 1..100");
  s.token = s.options.token.empty() ? random_token() : s.options.token;
  s.options.export_dir = make_export_dir(s.options.export_dir);
  Impl* const woken = impl_.get();
  s.data->set_wake([woken]() { woken->wake(); });  // more scene scores to show
  ServerOptions so;
  so.host = s.options.host;
  so.port = s.options.port;
  Impl* impl = impl_.get();
  s.server = std::make_unique<Server>(
      so, AccessPolicy(s.token, s.options.host), std::string(kEmbeddedPage),
      [impl](std::shared_ptr<ClientLink> link) -> std::shared_ptr<ClientHandler> {
        auto session =
            std::make_shared<Session>(impl->data, std::move(link), [impl]() { impl->wake(); });
        {
          std::lock_guard<std::mutex> lock(impl->mutex);
          impl->sessions.push_back(session);
        }
        impl->wake();
        return session;
      },
      s.downloads);
}

Studio::~Studio() {
  impl_->data->set_wake(nullptr);  // the data may outlive the studio
}

int Studio::port() const {
  return impl_->server->port();
}

std::string Studio::url() const {
  std::string host = impl_->options.host;
  if (host.find(':') != std::string::npos) host = "[" + host + "]";
  return "http://" + host + ":" + std::to_string(port()) + "/?token=" + impl_->token;
}

const fs::path& Studio::export_dir() const {
  return impl_->options.export_dir;
}

void Studio::stop() {
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    impl_->stopping = true;
    impl_->woken = true;
  }
  impl_->wake_cv.notify_one();
  impl_->server->stop();
}

void Studio::run() {
  Impl& s = *impl_;
  std::thread network([&s]() { s.server->run(); });
  struct JoinOnExit {
    std::thread& t;
    Studio& studio;
    ~JoinOnExit() {
      studio.stop();
      t.join();
    }
  } join{network, *this};

  // The render thread's GL: the UI's context and the 3D renderer's.
  UiRenderer ui;
  RendererOptions renderer_options;
  renderer_options.gl_context = ui.context_kind();
  std::unique_ptr<Renderer> renderer = create_renderer(Backend::GL, renderer_options);
  JpegEncoder jpeg;
  PreparedCache prepared;
  // Exports run beside the render thread, with their own GL contexts of the same kind.
  ExportWorker exporter([&s]() { s.wake(); });
  RenderResources resources{ui,
                            *renderer,
                            jpeg,
                            *s.downloads,
                            prepared,
                            exporter,
                            ui.context_kind(),
                            s.options.export_dir,
                            s.options.jpeg_quality};
  // Questions for the world model run as `occ ask` children, one at a time.
  std::unique_ptr<AskWorker> asker;
  if (s.options.world_model) {
    asker = std::make_unique<AskWorker>(s.options.world_model->occ, [&s]() { s.wake(); });
    resources.world_model = &*s.options.world_model;
    resources.asker = asker.get();
  }
  std::fprintf(stderr, "studio: rendering with %s; UI on %s\n", renderer->description().c_str(),
               ui.description().c_str());

  std::unique_lock<std::mutex> lock(s.mutex);
  while (!s.stopping) {
    s.woken = false;
    std::vector<std::shared_ptr<Session>> sessions = s.sessions;
    lock.unlock();
    std::optional<Clock::time_point> earliest;
    std::vector<std::shared_ptr<Session>> closed;
    for (auto& session : sessions) {
      if (session->closed()) {
        closed.push_back(session);
        continue;
      }
      const auto due = session->next_frame_due();
      if (!due) continue;
      if (*due <= Clock::now()) {
        const FrameTimes t = session->render(resources);
        if (s.options.log_frames)
          std::fprintf(stderr,
                       "studio: frame %.1f ms (ui %.1f, %d viewports %.1f, draw+read %.1f, "
                       "encode %.1f)\n",
                       t.total_ms, t.ui_ms, t.viewports_rendered, t.viewports_ms, t.draw_ms,
                       t.encode_ms);
        if (const auto again = session->next_frame_due())
          earliest = earliest ? std::min(*earliest, *again) : *again;
      } else {
        earliest = earliest ? std::min(*earliest, *due) : *due;
      }
    }
    for (auto& c : closed) c->release(ui);
    lock.lock();
    if (!closed.empty())
      s.sessions.erase(std::remove_if(s.sessions.begin(), s.sessions.end(),
                                      [&](const std::shared_ptr<Session>& x) {
                                        return std::find(closed.begin(), closed.end(), x) !=
                                               closed.end();
                                      }),
                       s.sessions.end());
    if (s.woken || s.stopping) continue;
    if (earliest) {
      s.wake_cv.wait_until(lock, *earliest, [&s]() { return s.woken || s.stopping; });
    } else {
      s.wake_cv.wait(lock, [&s]() { return s.woken || s.stopping; });
    }
  }
  lock.unlock();
  for (auto& session : s.sessions) session->release(ui);
  s.sessions.clear();
}

}  // namespace occ::studio
