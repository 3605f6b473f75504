// occ studio: the interactive studio in a browser (or, with --window, in a native window). Opens a
// dataset (or one labels.npz) and its forecasts, prints one URL with a fresh access token, and
// serves until Ctrl-C. The UI is drawn on this machine (offscreen GL) and streamed, so it works
// over `ssh -L` with nothing installed on the laptop but a browser. docs/STUDIO.md is the user's
// guide.
#include <csignal>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <pthread.h>

#include <CLI/CLI.hpp>

#include "app/commands.h"
#include "scenes/error.h"
#include "studio/access.h"
#include "studio/studio.h"
#include "studio/studio_data.h"
#include "studio/window.h"

namespace occ::app {
namespace {

struct StudioArgs {
  std::string data;
  std::vector<std::string> forecasts;
  std::string host = "127.0.0.1";
  int port = 0;
  std::string exports;
  int jpeg_quality = 85;
  bool log_frames = false;
  bool window = false;
  int window_frames = 0;          // hidden, for tests: close after this many frames
  std::string window_screenshot;  // hidden, for tests: the window's last frame as a PNG
  std::string window_state;       // hidden, for tests: the state message after each frame
  std::string world_model, actions, text_tokenizer, tokens;  // the Ask window's `occ ask`
};

// The Ask window's world model, checked now (a missing file is an error before the studio
// starts); `occ ask` runs as a child of this same executable.
std::optional<studio::WorldModelSetup> world_model_of(const StudioArgs& a) {
  if (a.world_model.empty()) {
    if (!a.actions.empty() || !a.text_tokenizer.empty() || !a.tokens.empty())
      throw Error("studio", "--actions, --text-tokenizer and --tokens need --world-model");
    return std::nullopt;
  }
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) throw Error("/proc/self/exe", "cannot find the occ executable: " + ec.message());
  return studio::resolve_world_model(self, a.world_model, a.actions, a.text_tokenizer, a.tokens);
}

// Runs app.run() while one thread waits for the (blocked) SIGINT / SIGTERM and calls app.stop();
// the browser studio and the window share it.
template <class App>
void run_until_signal(App& app, const sigset_t& signals) {
  std::thread watcher([&app, signals]() {
    int sig = 0;
    sigwait(&signals, &sig);
    if (sig == SIGINT || sig == SIGTERM) app.stop();
  });
  struct Unblock {
    std::thread& w;
    ~Unblock() {
      // Wake the watcher if run() ended for another reason.
      pthread_kill(w.native_handle(), SIGTERM);
      w.join();
    }
  } unblock{watcher};
  app.run();
}

void run_window(const StudioArgs& a, std::shared_ptr<studio::StudioData> data, sigset_t signals) {
  studio::WindowOptions options;
  options.export_dir = a.exports;
  options.log_frames = a.log_frames;
  options.close_after_frames = a.window_frames;
  options.screenshot = a.window_screenshot;
  options.state_file = a.window_state;
  options.world_model = world_model_of(a);
  studio::StudioWindow window(data, options);
  std::fprintf(stderr,
               "studio: %s, %zu scene(s), %zu forecast folder(s) in a window; exports go "
               "to %s\n",
               a.data.c_str(), data->dataset().scenes.size(), data->forecasts().size(),
               window.export_dir().c_str());
  run_until_signal(window, signals);
  std::fprintf(stderr, "studio: window closed\n");
}

void run_studio(const StudioArgs& a) {
  std::vector<std::filesystem::path> forecasts(a.forecasts.begin(), a.forecasts.end());
  auto data = studio::StudioData::open(a.data, forecasts);

  studio::StudioOptions options;
  options.host = a.host;
  options.port = a.port;
  options.export_dir = a.exports;
  options.jpeg_quality = a.jpeg_quality;
  options.log_frames = a.log_frames;
  options.world_model = world_model_of(a);

  // Ctrl-C / SIGTERM end the studio cleanly: the signals are blocked in every thread and one
  // thread waits for them (no work in a signal handler).
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  if (a.window) {
    run_window(a, data, signals);
    return;
  }
  studio::Studio app(data, options);
  if (!studio::is_loopback_host(a.host))
    std::fprintf(stderr,
                 "studio: WARNING: listening on %s, not loopback: anyone who can reach this "
                 "address and has the token can use the studio and read its exports. Prefer "
                 "the default 127.0.0.1 with `ssh -L`.\n",
                 a.host.c_str());
  std::fprintf(stderr, "studio: %s, %zu scene(s), %zu forecast folder(s); exports go to %s\n",
               a.data.c_str(), data->dataset().scenes.size(), data->forecasts().size(),
               app.export_dir().c_str());
  std::printf("studio: %s\n", app.url().c_str());
  std::fflush(stdout);

  run_until_signal(app, signals);
  std::fprintf(stderr, "studio: stopped\n");
}

}  // namespace

void add_studio_command(CLI::App& app) {
  auto args = std::make_shared<StudioArgs>();
  CLI::App* cmd = app.add_subcommand(
      "studio",
      "Interactive studio in the browser: scrub, orbit, compare forecasts with ground truth, "
      "export what you see.");
  cmd->footer(
      "Prints 'studio: http://127.0.0.1:PORT/?token=TOKEN'. On a remote server: ssh -L "
      "PORT:127.0.0.1:PORT server, then open the link locally. With --window, the same studio "
      "opens in a window on this machine's display instead. See docs/STUDIO.md.");
  cmd->add_option("data", args->data,
                  "dataset root (occ_infos.json, gts/), a labels.npz or a folder holding one")
      ->required();
  cmd->add_option("--forecast,-f", args->forecasts,
                  "forecast folder (forecast.json + <scene>/<token>/forecast.npz); repeatable");
  cmd->add_option("--host", args->host,
                  "address to listen on; anything but loopback prints a warning")
      ->capture_default_str();
  cmd->add_option("--port", args->port, "port (0 = a free one)")->capture_default_str();
  cmd->add_option("--exports", args->exports,
                  "folder for exported files (default: a new folder in the temp dir)");
  cmd->add_option("--jpeg-quality", args->jpeg_quality, "quality of streamed frames, 1..100")
      ->capture_default_str();
  cmd->add_flag("--log-frames", args->log_frames, "print each frame's timings on stderr");
  cmd->add_flag("--window", args->window,
                "open the studio in a window on this machine's display (GLFW) instead of serving "
                "it to a browser; --host, --port and --jpeg-quality do not apply");
  // Test hooks for --window (tests/studio/test_window.cpp), hidden from --help.
  cmd->add_option("--world-model", args->world_model,
                  "a world-model run folder or its world_model.safetensors: the Ask window asks "
                  "it about the frame on screen (occ ask in a child process)");
  cmd->add_option("--actions", args->actions,
                  "the world model's action bins [beside the weights] (with --world-model)");
  cmd->add_option("--text-tokenizer", args->text_tokenizer,
                  "the world model's text tokenizer [beside the weights] (with --world-model)");
  cmd->add_option("--tokens", args->tokens,
                  "the dataset's token cache [DATA/tokens] (with --world-model)");
  cmd->add_option("--window-frames", args->window_frames)->group("");
  cmd->add_option("--window-screenshot", args->window_screenshot)->group("");
  cmd->add_option("--window-state", args->window_state)->group("");
  cmd->callback([args] { run_studio(*args); });
}

}  // namespace occ::app
