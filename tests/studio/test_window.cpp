// `occ studio --window`: the studio in a native (GLFW) window. Under Xvfb (xvfb-run, Debian's
// xvfb + xauth) the real executable draws a few frames and writes the window's framebuffer as
// shown, which must be the studio's UI (legend swatches, dark ImGui panels, rendered viewports);
// without a display it must fail with a clear occ::Error, in the library and on the command line.
// Fails, never skips, when xvfb-run is missing.
#include <gtest/gtest.h>

#include <stdlib.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <set>
#include <string>

#include <nlohmann/json.hpp>

#include "exports/png.h"
#include "scenes/classes.h"
#include "scenes/error.h"
#include "studio/studio_data.h"
#include "studio/window.h"
#include "studio_world.h"

namespace occ::studio {
namespace {

namespace fs = std::filesystem;

fs::path out_dir() {
  const fs::path d = fs::path(OCC_BINARY_DIR) / "test_data" / "studio_window";
  fs::create_directories(d);
  return d;
}

std::string quoted(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string text_of(const fs::path& p) {
  std::ifstream f(p);
  return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

// Runs a shell command with stdout and stderr into `log`; returns the exit status (-1: killed).
int run(const std::string& command, const fs::path& log) {
  const int rc = std::system((command + " > " + quoted(log.string()) + " 2>&1").c_str());
  if (rc == -1 || !WIFEXITED(rc)) return -1;
  return WEXITSTATUS(rc);
}

// Sets or unsets environment variables for one scope.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    had_ = std::getenv(name) != nullptr;
    if (value != nullptr) {
      setenv(name, value, 1);
    } else {
      unsetenv(name);
    }
  }
  ~ScopedEnv() {
    if (had_) {
      setenv(name_, old_.c_str(), 1);
    } else {
      unsetenv(name_);
    }
  }

 private:
  const char* name_;
  std::string old_;
  bool had_ = false;
};

std::string window_error(const std::shared_ptr<StudioData>& data) {
  WindowOptions options;
  options.export_dir = out_dir() / "exports-none";
  try {
    StudioWindow window(data, options);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(StudioWindow, NoDisplayIsAClearErrorSuggestingTheBrowser) {
  const auto& world = test::studio_world();
  auto data = StudioData::open(world.data, {world.copy});
  {
    ScopedEnv display("DISPLAY", nullptr), wayland("WAYLAND_DISPLAY", nullptr);
    const std::string e = window_error(data);
    EXPECT_NE(e.find("no display"), std::string::npos) << e;
    EXPECT_NE(e.find("DISPLAY"), std::string::npos) << e;
    EXPECT_NE(e.find("without --window"), std::string::npos) << e;
  }
  {
    // A display that is named but not there: GLFW cannot open it.
    ScopedEnv display("DISPLAY", ":4321"), wayland("WAYLAND_DISPLAY", nullptr);
    const std::string e = window_error(data);
    EXPECT_NE(e.find("cannot open the display :4321"), std::string::npos) << e;
    EXPECT_NE(e.find("without --window"), std::string::npos) << e;
  }
}

TEST(StudioWindow, NoDisplayOnTheCommandLineExitsWithTheError) {
  ASSERT_TRUE(fs::exists(OCC_EXECUTABLE)) << "occ is not built at " << OCC_EXECUTABLE;
  const auto& world = test::studio_world();
  const fs::path log = out_dir() / "no-display.log";
  const int rc = run("env -u DISPLAY -u WAYLAND_DISPLAY " + quoted(OCC_EXECUTABLE) + " studio " +
                         quoted(world.data.string()) + " --window",
                     log);
  const std::string text = text_of(log);
  EXPECT_EQ(rc, 1) << text;  // an occ::Error, not a crash or a signal
  EXPECT_NE(text.find("occ: error: studio --window: no display"), std::string::npos) << text;
  EXPECT_NE(text.find("without --window"), std::string::npos) << text;
  EXPECT_EQ(text.find("studio: http"), std::string::npos) << text;  // no server either
}

TEST(StudioWindow, UnderXvfbTheWindowShowsTheStudio) {
  ASSERT_TRUE(fs::exists(OCC_EXECUTABLE)) << "occ is not built at " << OCC_EXECUTABLE;
  ASSERT_EQ(std::system("command -v xvfb-run > /dev/null 2>&1 && command -v xauth > /dev/null"), 0)
      << "xvfb-run or xauth is missing (Debian's xvfb and xauth; scripts/install-deps.sh): the "
         "window test cannot run";
  const auto& world = test::studio_world();
  const fs::path shot = out_dir() / "window.png";
  fs::remove(shot);
  const fs::path log = out_dir() / "xvfb.log";
  // Each window test's xvfb-run -a searches from its own display number: they run in parallel,
  // and two xvfb-run -a starting together can pick the same free one.
  const int rc =
      run("xvfb-run -a -n 150 -s '-screen 0 1920x1080x24' " + quoted(OCC_EXECUTABLE) + " studio " +
              quoted(world.data.string()) + " -f " + quoted(world.copy.string()) +
              " --window --window-frames 4" + " --window-screenshot " + quoted(shot.string()) +
              " --exports " + quoted((out_dir() / "exports").string()),
          log);
  const std::string text = text_of(log);
  ASSERT_EQ(rc, 0) << text;
  EXPECT_NE(text.find("UI on GLFW window"), std::string::npos) << text;
  EXPECT_EQ(text.find("studio: http"), std::string::npos) << text;  // a window, no server
  ASSERT_TRUE(fs::exists(shot)) << text;

  const ImageRGBA image = read_png(shot);
  ASSERT_EQ(image.width, 1600);  // the window's framebuffer (WindowOptions' default size)
  ASSERT_EQ(image.height, 900);
  std::set<uint32_t> colours;
  auto pixel = [&](int x, int y) {
    const uint8_t* p = image.at(x, y);
    return std::array<int, 3>{p[0], p[1], p[2]};
  };
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      const auto p = pixel(x, y);
      colours.insert(uint32_t(p[0]) << 16 | uint32_t(p[1]) << 8 | uint32_t(p[2]));
    }
  EXPECT_GT(colours.size(), 1000u) << "the window is blank or nearly so";

  // The Classes window: every class's legend swatch, exactly its OccWorld colour.
  for (int c = 0; c < kNumSemanticClasses; ++c) {
    const Rgb rgb = class_color(c, Palette::OccWorld);
    int n = 0;
    for (int y = 0; y < image.height; ++y)
      for (int x = 0; x < 340; ++x) {
        const auto p = pixel(x, y);
        n += p[0] == rgb.r && p[1] == rgb.g && p[2] == rgb.b;
      }
    EXPECT_GE(n, 30) << "no legend swatch of " << class_name(c) << " in the window";
  }
  // The side panels are ImGui's dark windows; the viewports hold rendered, colourful scenes.
  int dark = 0, left = 0, colourful = 0, right = 0;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      const auto p = pixel(x, y);
      const int hi = std::max({p[0], p[1], p[2]}), lo = std::min({p[0], p[1], p[2]});
      if (x < 300) {
        ++left;
        dark += hi < 48;
      } else if (x >= 400 && y >= 60 && y < 740) {
        ++right;
        colourful += hi - lo > 60;
      }
    }
  EXPECT_GT(dark, left / 2) << "the left side is not the studio's dark panels";
  EXPECT_GT(colourful, right / 4) << "the viewports show no rendered scene";
}

// The window takes input through ImGui's GLFW backend: a real (X) click on Play plays.
TEST(StudioWindow, UnderXvfbAClickOnPlayPlays) {
  ASSERT_TRUE(fs::exists(OCC_EXECUTABLE)) << "occ is not built at " << OCC_EXECUTABLE;
  ASSERT_TRUE(fs::exists(OCC_WINDOW_CLICK)) << "the click helper is not built";
  ASSERT_EQ(std::system("command -v xvfb-run > /dev/null 2>&1 && command -v xauth > /dev/null"), 0)
      << "xvfb-run or xauth is missing (Debian's xvfb and xauth; scripts/install-deps.sh): the "
         "window test cannot run";
  const auto& world = test::studio_world();
  const fs::path state = out_dir() / "click-state.json";
  fs::remove(state);
  const std::string studio =
      quoted(OCC_EXECUTABLE) + " studio " + quoted(world.data.string()) + " -f " +
      quoted(world.copy.string()) + " --window --window-frames 60 --window-state " +
      quoted(state.string()) + " --exports " + quoted((out_dir() / "exports").string());
  // The studio in the background, the helper clicks once the first frame is up; the helper's
  // failure is exit 10, else the studio's status.
  const std::string script = studio + " & P=$!; " + quoted(OCC_WINDOW_CLICK) + " " +
                             quoted(state.string()) +
                             " play; H=$?; wait $P; O=$?; [ $H -eq 0 ] || exit 10; exit $O";
  const fs::path log = out_dir() / "click.log";
  const int rc = run("xvfb-run -a -n 170 -s '-screen 0 1920x1080x24' sh -c " + quoted(script), log);
  const std::string text = text_of(log);
  ASSERT_EQ(rc, 0) << text;
  const std::string last = text_of(state);
  const nlohmann::json j = nlohmann::json::parse(last, nullptr, false);
  ASSERT_TRUE(j.is_object()) << last;
  EXPECT_EQ(j.value("t", ""), "state") << last;
  EXPECT_TRUE(j.value("playing", false)) << "the click on Play did not reach the UI\n"
                                         << text << "\n"
                                         << last;
}

}  // namespace
}  // namespace occ::studio
