// Fault injection for every command that writes (docs/ROBUSTNESS.md): each is SIGKILLed at
// random points and must leave, under every final file name, either the old file or a complete
// new one (scenes/atomic_file.h); a full disk must give a clear error and no partial file; and
// training killed mid-run must resume to bit-identical weights.
#include <sched.h>
#include <signal.h>
#include <sys/mount.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <map>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "model/safetensors.h"
#include "scenes/atomic_file.h"
#include "scenes/error.h"
#include "scenes/npy.h"
#include "scenes/occ3d_io.h"

namespace fs = std::filesystem;

namespace {

const fs::path kOcc = fs::path(OCC_BINARY_DIR) / "bin" / "occ";

struct Result {
  int status = -1;  // exit status, or 128 + signal
  std::string log;  // stdout + stderr
  double seconds = 0;
};

// Runs occ with `args`; kills it with SIGKILL after `kill_after` seconds when that is > 0.
// `before_exec` runs in the child (resource limits).
Result run_occ(const std::vector<std::string>& args, double kill_after = 0,
               const std::function<void()>& before_exec = {}) {
  const fs::path log = fs::temp_directory_path() / ("occ_fault_log_" + std::to_string(::getpid()));
  const auto start = std::chrono::steady_clock::now();
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    if (before_exec) before_exec();
    std::vector<char*> argv{const_cast<char*>(kOcc.c_str())};
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(kOcc.c_str(), argv.data());
    std::_Exit(127);
  }
  int status = 0;
  if (kill_after > 0) {
    // Poll so that a command finishing early is not waited for.
    const auto deadline = start + std::chrono::duration<double>(kill_after);
    while (std::chrono::steady_clock::now() < deadline && ::waitpid(pid, &status, WNOHANG) == 0)
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    if (::waitpid(pid, &status, WNOHANG) == 0) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
    }
  } else {
    ::waitpid(pid, &status, 0);
  }
  Result r;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.log = occ::read_file(log);
  fs::remove(log);
  return r;
}

bool is_temporary(const fs::path& p) {
  return p.filename().string().find(".tmp.") != std::string::npos;
}

std::map<fs::path, std::string> snapshot(const fs::path& root) {
  std::map<fs::path, std::string> files;
  if (!fs::exists(root)) return files;
  if (fs::is_regular_file(root)) {
    files[root] = occ::read_file(root);
    return files;
  }
  for (const auto& e : fs::recursive_directory_iterator(root))
    if (e.is_regular_file() && !is_temporary(e.path())) files[e.path()] = occ::read_file(e.path());
  return files;
}

bool ends_with(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

// Is `bytes` a complete file of its kind? Used where a command's output is not byte-for-byte
// reproducible (video encoders, timings in reports).
std::string incomplete_reason(const fs::path& p, const std::string& bytes) {
  const std::string ext = p.extension().string();
  try {
    if (ext == ".npz") {
      occ::parse_npz(bytes.data(), bytes.size(), p.string());
    } else if (ext == ".npy") {
      occ::parse_npy(bytes.data(), bytes.size(), p.string());
    } else if (ext == ".json") {
      (void)nlohmann::json::parse(bytes);
    } else if (ext == ".safetensors") {
      occ::model::parse_safetensors(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(),
                                    p.string());
    } else if (ext == ".png") {
      if (bytes.compare(0, 8, "\x89PNG\r\n\x1a\n") != 0 ||
          !ends_with(bytes, std::string("IEND\xae\x42\x60\x82", 8)))
        return "PNG without its signature or IEND chunk";
    } else if (ext == ".pdf") {
      if (bytes.compare(0, 5, "%PDF-") != 0 ||
          bytes.find("%%EOF", bytes.size() - 16) == std::string::npos)
        return "PDF without %%EOF";
    } else if (ext == ".svg") {
      if (bytes.find("</svg>") == std::string::npos) return "SVG without </svg>";
    } else if (ext == ".glb") {
      uint32_t length = 0;
      if (bytes.size() >= 12) std::memcpy(&length, bytes.data() + 8, 4);
      if (bytes.compare(0, 4, "glTF") != 0 || length != bytes.size())
        return "glb of the wrong length";
    } else if (ext == ".mp4" || ext == ".mov") {
      // Top-level boxes must tile the file exactly, with the index (moov) present.
      size_t at = 0;
      bool moov = false;
      while (at + 8 <= bytes.size()) {
        uint64_t size = (uint64_t(uint8_t(bytes[at])) << 24) |
                        (uint64_t(uint8_t(bytes[at + 1])) << 16) |
                        (uint64_t(uint8_t(bytes[at + 2])) << 8) | uint64_t(uint8_t(bytes[at + 3]));
        if (bytes.compare(at + 4, 4, "moov") == 0) moov = true;
        if (size < 8) return "MP4 box of size < 8";
        at += size;
      }
      if (at != bytes.size() || !moov) return "MP4 whose boxes do not end at the end of the file";
    } else {
      return "no validator for " + ext + " and it matches neither the old nor the new file";
    }
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

// Every file under a final name is the old file, the uninterrupted run's file, or complete.
void expect_old_or_complete(const fs::path& out, const std::map<fs::path, std::string>& old_files,
                            const std::map<fs::path, std::string>& new_files,
                            const std::string& context) {
  for (const auto& [path, bytes] : snapshot(out)) {
    auto o = old_files.find(path), n = new_files.find(path);
    if ((o != old_files.end() && o->second == bytes) ||
        (n != new_files.end() && n->second == bytes))
      continue;
    const std::string why = incomplete_reason(path, bytes);
    EXPECT_EQ(why, "") << context << ": " << path << " (" << bytes.size() << " bytes) is partial";
  }
}

struct Fixture {
  fs::path dir = fs::temp_directory_path() / ("occ_fault_" + std::to_string(::getpid()));
  fs::path data = dir / "D";
  fs::path forecast = dir / "fc";
  std::string scene;  // a val scene
};

// A two-scene dataset (one val) of 12 frames and a warp forecast of it, made once.
const Fixture& fixture() {
  static Fixture* f = [] {
    auto* x = new Fixture;
    fs::remove_all(x->dir);
    fs::create_directories(x->dir);
    Result g = run_occ({"generate", "-o", x->data.string(), "-n", "2", "--frames", "12",
                        "--val-ratio", "0.5", "--seed", "3", "-q"});
    EXPECT_EQ(g.status, 0) << g.log;
    Result fc = run_occ({"forecast", "--method", "warp", "--data", x->data.string(), "--split",
                         "val", "-o", x->forecast.string(), "-q"});
    EXPECT_EQ(fc.status, 0) << fc.log;
    const occ::Dataset ds = occ::read_dataset(x->data);
    x->scene = ds.split("val").front()->name;
    return x;
  }();
  return *f;
}

struct Writer {
  std::string name;
  fs::path out;                                 // the final output (file or folder)
  std::vector<std::string> old_args, new_args;  // an older output, then the run that is killed
};

std::vector<Writer> writers() {
  const Fixture& f = fixture();
  const std::string D = f.data.string(), FC = f.forecast.string();
  const fs::path o = f.dir / "out";
  const std::string sample = f.scene + "/6";
  std::vector<Writer> w;
  w.push_back(
      {"generate",
       o / "gen",
       {"generate", "-o", (o / "gen").string(), "-n", "1", "--frames", "6", "--seed", "1", "-q"},
       {"generate", "-o", (o / "gen").string(), "-n", "2", "--frames", "8", "--seed", "2",
        "--force", "-q"}});
  w.push_back({"forecast",
               o / "fc",
               {"forecast", "--method", "copy", "--data", D, "--split", "val", "-o",
                (o / "fc").string(), "-q"},
               {"forecast", "--method", "warp", "--data", D, "--split", "val", "-o",
                (o / "fc").string(), "-q"}});
  w.push_back(
      {"eval",
       o / "eval",
       {"eval", "--data", D, "-f", FC, "--convention", "occ3d", "-o", (o / "eval").string(), "-q"},
       {"eval", "--data", D, "-f", FC, "--convention", "occworld", "-o", (o / "eval").string(),
        "-q"}});
  w.push_back({"video",
               o / "v.mp4",
               {"video", "--data", D, "--scene", f.scene, "--forecast", FC, "--size", "320x180", "-o",
                (o / "v.mp4").string(), "-q"},
               {"video", "--data", D, "--scene", f.scene, "--forecast", FC, "--size", "480x270", "--layout",
                "triple", "-o", (o / "v.mp4").string(), "-q"}});
  w.push_back({"figure",
               o / "fig",
               {"figure", "--data", D, "--sample", sample, "-f", FC, "--width", "4", "--dpi", "60", "-o",
                (o / "fig" / "f.png").string(), "-o", (o / "fig" / "f.pdf").string(), "-q"},
               {"figure", "--data", D, "--sample", sample, "-f", FC, "--width", "6", "--dpi", "80", "-o",
                (o / "fig" / "f.png").string(), "-o", (o / "fig" / "f.pdf").string(), "-q"}});
  w.push_back({"export-mesh",
               o / "m.glb",
               {"export-mesh", f.scene + "/2", "--data", D, "-o", (o / "m.glb").string()},
               {"export-mesh", sample, "--data", D, "-o", (o / "m.glb").string()}});
  w.push_back({"tokenize",
               o / "tok",
               {"tokenize", D, "--split", "train", "-o", (o / "tok").string(), "-q"},
               {"tokenize", D, "--split", "val", "-o", (o / "tok").string(), "-q"}});
  w.push_back({"reconstruct",
               o / "recon",
               {"reconstruct", D, "--split", "train", "-o", (o / "recon").string(), "-q"},
               {"reconstruct", D, "--split", "val", "-o", (o / "recon").string(), "-q"}});
  return w;
}

}  // namespace

// Each writer: an old output, an uninterrupted new one (the reference), then runs killed at
// random points of the new run; the seed is fixed so that a failure reproduces.
TEST(FaultInjection, KilledWritersLeaveOldOrCompleteFiles) {
  ASSERT_TRUE(fs::exists(kOcc)) << kOcc;
  std::mt19937 rng(20261219);
  for (const Writer& w : writers()) {
    SCOPED_TRACE(w.name);
    fs::remove_all(w.out);
    Result old_run = run_occ(w.old_args);
    ASSERT_EQ(old_run.status, 0) << old_run.log;
    const auto old_files = snapshot(w.out);
    Result ref = run_occ(w.new_args);
    ASSERT_EQ(ref.status, 0) << ref.log;
    const auto new_files = snapshot(w.out);
    ASSERT_FALSE(new_files.empty());
    for (int trial = 0; trial < 4; ++trial) {
      // Back to the old output, then kill the new run somewhere in its duration.
      fs::remove_all(w.out);
      for (const auto& [path, bytes] : old_files) occ::write_text_atomic(path, bytes);
      const double at = std::uniform_real_distribution<double>(0.02, 1.0)(rng) * ref.seconds;
      Result killed = run_occ(w.new_args, at);
      const std::string context = w.name + " killed after " + std::to_string(at) + " s of " +
                                  std::to_string(ref.seconds) + " s (status " +
                                  std::to_string(killed.status) + ")";
      expect_old_or_complete(w.out, old_files, new_files, context);
    }
    std::printf("[ fault    ] %-12s %zu files, killed 4 times within %.2f s\n", w.name.c_str(),
                new_files.size(), ref.seconds);
  }
}

namespace {

// Where a full disk is made: a 512 kB tmpfs in a private mount namespace when this process may
// make one (root, or an unprivileged user namespace); otherwise RLIMIT_FSIZE makes every write
// past 16 kB fail (EFBIG, the same code path as ENOSPC).
struct FullDisk {
  fs::path dir;
  bool tmpfs = false;
  std::function<void()> limit;  // for the child, when not tmpfs
};

FullDisk make_full_disk(const fs::path& dir) {
  FullDisk d{dir};
  fs::create_directories(dir);
  static bool in_namespace = [] {
    if (::geteuid() != 0 && ::unshare(CLONE_NEWUSER | CLONE_NEWNS) != 0) return false;
    if (::geteuid() == 0 && ::unshare(CLONE_NEWNS) != 0) return false;
    return ::mount("none", "/", nullptr, MS_REC | MS_PRIVATE, nullptr) == 0;
  }();
  if (in_namespace && ::mount("tmpfs", dir.c_str(), "tmpfs", 0, "size=512k") == 0) {
    d.tmpfs = true;
  } else {
    d.limit = [] {
      ::signal(SIGXFSZ, SIG_IGN);
      rlimit r{16 * 1024, 16 * 1024};
      ::setrlimit(RLIMIT_FSIZE, &r);
    };
  }
  return d;
}

}  // namespace

TEST(FaultInjection, FullDiskGivesAClearErrorAndNoPartialFile) {
  const Fixture& f = fixture();
  const std::string D = f.data.string(), FC = f.forecast.string();
  FullDisk disk = make_full_disk(f.dir / "full");
  std::printf("[ disk     ] %s\n", disk.tmpfs ? "512 kB tmpfs" : "RLIMIT_FSIZE 16 kB");
  const fs::path o = disk.dir;
  const std::vector<std::pair<std::string, std::vector<std::string>>> commands = {
      {"generate", {"generate", "-o", (o / "gen").string(), "-n", "1", "--frames", "12", "-q"}},
      {"forecast",
       {"forecast", "--method", "warp", "--data", D, "--split", "val", "-o", (o / "fc").string(),
        "-q"}},
      {"video",
       {"video", "--data", D, "--scene", f.scene, "--forecast", FC, "--size", "1280x720", "-o",
        (o / "v.mp4").string(), "-q"}},
      {"figure",
       {"figure", "--data", D, "--sample", f.scene + "/6", "-f", FC, "--width", "20", "--dpi", "300", "-o",
        (o / "f.png").string(), "-q"}},
      {"export-mesh", {"export-mesh", f.scene + "/6", "--data", D, "-o", (o / "m.ply").string()}},
      {"reconstruct", {"reconstruct", D, "--split", "val", "-o", (o / "recon").string(), "-q"}},
  };
  for (const auto& [name, args] : commands) {
    SCOPED_TRACE(name);
    // Fill the disk up to all but a few kB, so the command's output cannot fit.
    for (const auto& e : fs::directory_iterator(o)) fs::remove_all(e.path());
    if (disk.tmpfs) {
      std::FILE* filler = std::fopen((o / "filler").c_str(), "wb");
      std::vector<char> block(4096, 'x');
      while (std::fwrite(block.data(), 1, block.size(), filler) == block.size()) {
      }
      std::fclose(filler);
      fs::resize_file(o / "filler", fs::file_size(o / "filler") - 16 * 1024);
    }
    Result r = run_occ(args, 0, disk.limit);
    EXPECT_NE(r.status, 0) << name << " succeeded on a full disk:\n" << r.log;
    EXPECT_LT(r.status, 128) << name << " crashed on a full disk:\n" << r.log;
    const bool clear = r.log.find("No space left") != std::string::npos ||
                       r.log.find("File too large") != std::string::npos ||
                       r.log.find("disk full") != std::string::npos;
    EXPECT_TRUE(clear) << name << ": the error does not say the disk is full:\n" << r.log;
    for (const auto& [path, bytes] : snapshot(o)) {
      if (path.filename() == "filler") continue;
      EXPECT_EQ(incomplete_reason(path, bytes), "") << name << " left a partial " << path;
    }
    for (const auto& e : fs::recursive_directory_iterator(o))
      EXPECT_FALSE(is_temporary(e.path())) << name << " left its temporary " << e.path();
  }
  if (disk.tmpfs) ::umount(disk.dir.c_str());
}

// occ train killed at random points after its first checkpoint, then resumed: the final
// weights equal an uninterrupted run's, bit for bit.
TEST(FaultInjection, TrainingKilledMidRunResumesBitIdentically) {
  const Fixture& f = fixture();
  const std::string D = f.data.string();
  const fs::path config = f.dir / "tiny.json";
  occ::write_text_atomic(config, R"({"name": "tiny", "grid_x": 200, "grid_y": 200, "grid_z": 16,
    "height_embed": 4, "label_embed": 4, "point_hidden": 8, "encoder_channels": [8, 8, 8, 8],
    "downsample": 8, "swin_blocks": 2, "swin_heads": 2, "swin_window": 5, "swin_mlp_ratio": 2.0,
    "latent_channels": 16, "codebook_size": 32, "revive_every": 2, "decoder_channels": [16, 8, 8],
    "voxel_channels": 4, "class_hidden": 8})");
  auto train = [&](const fs::path& out, bool resume) {
    std::vector<std::string> a = {"train",
                                  "tokenizer",
                                  D,
                                  "-o",
                                  out.string(),
                                  "--config",
                                  config.string(),
                                  "--steps",
                                  "8",
                                  "--batch",
                                  "1",
                                  "--checkpoint-every",
                                  "1",
                                  "--val-every",
                                  "0",
                                  "--seed",
                                  "7",
                                  "--threads",
                                  "1",
                                  "-q"};
    if (resume) a.push_back("--resume");
    return a;
  };
  const fs::path full = f.dir / "train-full";
  Result ref = run_occ(train(full, false));
  ASSERT_EQ(ref.status, 0) << ref.log;
  const auto reference = snapshot(full);
  const fs::path weights = full / "checkpoint.safetensors";
  ASSERT_TRUE(reference.count(weights)) << "no checkpoint in " << full;
  std::mt19937 rng(7);
  for (int trial = 0; trial < 2; ++trial) {
    const fs::path split = f.dir / ("train-split" + std::to_string(trial));
    fs::remove_all(split);
    const double at = std::uniform_real_distribution<double>(0.4, 0.9)(rng) * ref.seconds;
    Result killed = run_occ(train(split, false), at);
    const std::string context =
        "killed after " + std::to_string(at) + " s of " + std::to_string(ref.seconds);
    expect_old_or_complete(split, {}, {}, context);
    // Killed before its first checkpoint, a run starts over; after it, it resumes.
    Result resumed = run_occ(train(split, fs::exists(split / "checkpoint.safetensors")));
    ASSERT_EQ(resumed.status, 0) << context << "\n" << resumed.log;
    const fs::path mine = split / fs::relative(weights, full);
    const auto a = occ::model::read_safetensors(weights), b = occ::model::read_safetensors(mine);
    ASSERT_EQ(a.tensors.size(), b.tensors.size());
    for (const auto& [name, t] : a.tensors)
      EXPECT_EQ(t.bytes, b.tensors.at(name).bytes) << context << ": tensor " << name << " differs";
    EXPECT_EQ(a.metadata.at("step"), b.metadata.at("step"));
  }
}
