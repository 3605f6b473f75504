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

// Runs `exe` with `args`; kills it with SIGKILL after `kill_after` seconds when that is > 0.
// `before_exec` runs in the child (resource limits).
Result run_program(const fs::path& exe, const std::vector<std::string>& args, double kill_after = 0,
                   const std::function<void()>& before_exec = {}) {
  const fs::path log = fs::temp_directory_path() / ("occ_fault_log_" + std::to_string(::getpid()));
  const auto start = std::chrono::steady_clock::now();
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    if (before_exec) before_exec();
    std::vector<char*> argv{const_cast<char*>(exe.c_str())};
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(exe.c_str(), argv.data());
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

Result run_occ(const std::vector<std::string>& args, double kill_after = 0,
               const std::function<void()>& before_exec = {}) {
  return run_program(kOcc, args, kill_after, before_exec);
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
  // train.log is a progress log opened for appending (a resumed run adds to it), line by line:
  // never replaced, so not written atomically, and a kill can only cut its last line.
  if (ext == ".log") return "";
  try {
    if (ext == ".npz") {
      occ::parse_npz(bytes.data(), bytes.size(), p.string());
    } else if (ext == ".npy") {
      occ::parse_npy(bytes.data(), bytes.size(), p.string());
    } else if (ext == ".json") {
      if (!nlohmann::json::accept(bytes)) return "not valid JSON";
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

// The files under final names in `out` that are neither the old file, nor the uninterrupted
// run's file, nor complete: one line for each (empty when the writer kept its promise).
std::vector<std::string> partial_files(const fs::path& out,
                                       const std::map<fs::path, std::string>& old_files,
                                       const std::map<fs::path, std::string>& new_files) {
  std::vector<std::string> partial;
  for (const auto& [path, bytes] : snapshot(out)) {
    auto o = old_files.find(path), n = new_files.find(path);
    if ((o != old_files.end() && o->second == bytes) ||
        (n != new_files.end() && n->second == bytes))
      continue;
    const std::string why = incomplete_reason(path, bytes);
    if (!why.empty())
      partial.push_back(path.string() + " (" + std::to_string(bytes.size()) + " bytes): " + why);
  }
  return partial;
}

void expect_old_or_complete(const fs::path& out, const std::map<fs::path, std::string>& old_files,
                            const std::map<fs::path, std::string>& new_files,
                            const std::string& context) {
  for (const std::string& p : partial_files(out, old_files, new_files))
    ADD_FAILURE() << context << ": partial file " << p;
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

// Every writing command with its output under `o`.
std::vector<Writer> writers(const fs::path& o) {
  const Fixture& f = fixture();
  const std::string D = f.data.string(), FC = f.forecast.string();
  const std::string sample = f.scene + "/6";
  // The forecast covers the frames with 5 of history and 6 of horizon: 4 and 5 of the 12.
  const std::string forecast_sample = f.scene + "/5";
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
               {"video", "--data", D, "--scene", f.scene, "--forecast", FC, "--size", "320x180",
                "-o", (o / "v.mp4").string(), "-q"},
               {"video", "--data", D, "--scene", f.scene, "--forecast", FC, "--size", "480x270",
                "--layout", "triple", "-o", (o / "v.mp4").string(), "-q"}});
  w.push_back(
      {"figure",
       o / "fig",
       {"figure", "--data", D, "--sample", forecast_sample, "-f", FC, "--width", "4", "--dpi", "60",
        "-o", (o / "fig" / "f.png").string(), "-o", (o / "fig" / "f.pdf").string(), "-q"},
       {"figure", "--data", D, "--sample", forecast_sample, "-f", FC, "--width", "6", "--dpi", "80",
        "-o", (o / "fig" / "f.png").string(), "-o", (o / "fig" / "f.pdf").string(), "-q"}});
  // The PDF alone: with the PNG first, a full disk stops the command before the vector file.
  w.push_back({"figure-pdf",
               o / "pdf",
               {"figure", "--data", D, "--sample", forecast_sample, "-f", FC, "--width", "4",
                "--dpi", "60", "-o", (o / "pdf" / "f.pdf").string(), "-q"},
               {"figure", "--data", D, "--sample", forecast_sample, "-f", FC, "--width", "6",
                "--dpi", "80", "--theme", "dark", "-o", (o / "pdf" / "f.pdf").string(), "-q"}});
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

namespace {

using Runner = std::function<Result(const std::vector<std::string>& args, double kill_after)>;

struct KillReport {
  size_t files = 0;    // in the uninterrupted run's output
  double seconds = 0;  // its duration
  int killed = 0;      // trials in which the process was killed (not finished before the kill)
  std::vector<std::string> partial;  // partial files under final names, with the trial
};

// An old output, an uninterrupted new one (the reference), then `trials` times: the old output
// restored and the new run SIGKILLed at a random point of its duration.
KillReport kill_at_random_points(const Runner& run, const fs::path& out,
                                 const std::vector<std::string>& old_args,
                                 const std::vector<std::string>& new_args, int trials,
                                 std::mt19937& rng) {
  KillReport report;
  fs::remove_all(out);
  Result old_run = run(old_args, 0);
  EXPECT_EQ(old_run.status, 0) << old_run.log;
  const auto old_files = snapshot(out);
  Result ref = run(new_args, 0);
  EXPECT_EQ(ref.status, 0) << ref.log;
  const auto new_files = snapshot(out);
  EXPECT_FALSE(new_files.empty()) << "no output in " << out;
  if (old_run.status != 0 || ref.status != 0 || new_files.empty()) return report;
  report.files = new_files.size();
  report.seconds = ref.seconds;
  for (int trial = 0; trial < trials; ++trial) {
    fs::remove_all(out);
    for (const auto& [path, bytes] : old_files) occ::write_text_atomic(path, bytes);
    const double at = std::uniform_real_distribution<double>(0.02, 1.0)(rng) * ref.seconds;
    Result killed = run(new_args, at);
    if (killed.status == 128 + SIGKILL) ++report.killed;
    for (const std::string& p : partial_files(out, old_files, new_files))
      report.partial.push_back("killed after " + std::to_string(at) + " s of " +
                               std::to_string(ref.seconds) + " s (status " +
                               std::to_string(killed.status) + "): " + p);
  }
  return report;
}

}  // namespace

// Each writer is killed at random points of its run; the seed is fixed so that a failure
// reproduces.
TEST(FaultInjection, KilledWritersLeaveOldOrCompleteFiles) {
  ASSERT_TRUE(fs::exists(kOcc)) << kOcc;
  std::mt19937 rng(20261219);
  const Runner occ = [](const std::vector<std::string>& args, double at) {
    return run_occ(args, at);
  };
  for (const Writer& w : writers(fixture().dir / "out")) {
    SCOPED_TRACE(w.name);
    const KillReport r = kill_at_random_points(occ, w.out, w.old_args, w.new_args, 4, rng);
    for (const std::string& p : r.partial) ADD_FAILURE() << w.name << " " << p;
    std::printf("[ fault    ] %-12s %zu files, %.2f s, killed %d of 4 times, %zu partial\n",
                w.name.c_str(), r.files, r.seconds, r.killed, r.partial.size());
  }
}

// The check above can fail: a writer that writes under the final name is caught, and the same
// writer going through occ::AtomicFile passes (tests/robustness/fault_probe_writer.cpp).
TEST(FaultInjection, TheKillCheckCatchesAWriterThatWritesInPlace) {
  const fs::path probe = FAULT_PROBE_WRITER;
  const fs::path out =
      fs::temp_directory_path() / ("occ_fault_probe_" + std::to_string(::getpid())) / "data.bin";
  std::mt19937 rng(5);
  for (const std::string mode : {"inplace", "atomic"}) {
    SCOPED_TRACE(mode);
    const Runner run = [&](const std::vector<std::string>& args, double at) {
      return run_program(probe, args, at);
    };
    const KillReport r = kill_at_random_points(run, out, {"atomic", out.string(), "1"},
                                               {mode, out.string(), "2"}, 6, rng);
    EXPECT_GE(r.killed, 4) << "the probe finished before most kills";
    if (mode == "inplace")
      EXPECT_GE(r.partial.size(), size_t(1)) << "an in-place writer went unnoticed";
    else
      EXPECT_TRUE(r.partial.empty()) << r.partial.front();
    std::printf("[ probe    ] %-8s killed %d of 6 times, %zu partial\n", mode.c_str(), r.killed,
                r.partial.size());
  }
  fs::remove_all(out.parent_path());
}

namespace {

// Two ways to fill the disk under a command, each sized from the command's uninterrupted output
// so that it fails in the middle of writing its largest file. "tmpfs": a 64 MiB tmpfs in a
// private mount namespace (root, or an unprivileged user namespace mapping this user), filled
// until half the largest new file is free: writes fail with ENOSPC. "fsize": RLIMIT_FSIZE of half
// the largest new file in the child: writes past it fail with EFBIG (the injected write error;
// works anywhere). EIO is not injected: that needs root's device mapper (dm-error), and an
// LD_PRELOAD shim over write() would miss what glibc's stdio writes through its internal __write
// (fwrite, and libzip and libpng on top of it).
struct FullDisk {
  std::string name;
  fs::path dir;
  bool tmpfs = false;
};

bool write_proc(const char* path, const std::string& text) {
  const int fd = ::open(path, O_WRONLY);
  if (fd < 0) return false;
  const bool ok = ::write(fd, text.data(), text.size()) == ssize_t(text.size());
  ::close(fd);
  return ok;
}

bool private_mount_namespace() {
  static const bool ok = [] {
    if (::geteuid() == 0) {
      if (::unshare(CLONE_NEWNS) != 0) return false;
    } else {
      const uid_t uid = ::geteuid();
      const gid_t gid = ::getegid();
      if (::unshare(CLONE_NEWUSER | CLONE_NEWNS) != 0) return false;
      // The same ids inside, so that files this process makes stay its user's.
      if (!write_proc("/proc/self/setgroups", "deny") ||
          !write_proc("/proc/self/uid_map",
                      std::to_string(uid) + " " + std::to_string(uid) + " 1") ||
          !write_proc("/proc/self/gid_map", std::to_string(gid) + " " + std::to_string(gid) + " 1"))
        return false;
    }
    return ::mount("none", "/", nullptr, MS_REC | MS_PRIVATE, nullptr) == 0;
  }();
  return ok;
}

// The tmpfs when this process may mount one (printed either way), then the RLIMIT_FSIZE disk.
std::vector<FullDisk> full_disks(const fs::path& root) {
  std::vector<FullDisk> disks;
  const fs::path tmpfs = root / "tmpfs";
  fs::create_directories(tmpfs);
  const bool mounted =
      private_mount_namespace() && ::mount("tmpfs", tmpfs.c_str(), "tmpfs", 0, "size=64m") == 0;
  std::printf("[ disk     ] tmpfs %s\n",
              mounted ? "mounted" : "not available (no mount namespace)");
  if (mounted) disks.push_back({"tmpfs", tmpfs, true});
  fs::create_directories(root / "fsize");
  disks.push_back({"fsize", root / "fsize", false});
  return disks;
}

void clear(const fs::path& dir) {
  for (const auto& e : fs::directory_iterator(dir)) fs::remove_all(e.path());
}

// Fills the tmpfs until only `room` bytes are free.
void fill(const FullDisk& disk, uint64_t room) {
  const fs::path filler = disk.dir / "filler";
  std::FILE* f = std::fopen(filler.c_str(), "wb");
  ASSERT_NE(f, nullptr);
  std::vector<char> block(4096, 'x');
  while (std::fwrite(block.data(), 1, block.size(), f) == block.size()) {
  }
  std::fclose(f);
  const uint64_t size = fs::file_size(filler);
  ASSERT_GT(size, room) << "the tmpfs is too small for the old output and the room";
  fs::resize_file(filler, size - room);
}

uint64_t total_bytes(const std::map<fs::path, std::string>& files, bool largest_only) {
  uint64_t n = 0;
  for (const auto& [path, bytes] : files)
    n = largest_only ? std::max<uint64_t>(n, bytes.size()) : n + bytes.size();
  return n;
}

// The text after "occ: error: " (the what() of the exception that ended the command), or "".
std::string error_line(const std::string& log) {
  const std::string tag = "occ: error: ";
  const size_t at = log.find(tag);
  if (at == std::string::npos) return "";
  const size_t end = log.find('\n', at);
  return log.substr(at + tag.size(), end == std::string::npos ? end : end - at - tag.size());
}

// What went wrong when a command ran out of disk: it succeeded or crashed; its error is not an
// occ::Error ("occ: error: <file>: <what>") naming a file under `dir` and saying that the disk is
// full; an earlier file is gone or changed into something that is neither the new file nor a
// complete one; it left a partial file or a temporary.
std::vector<std::string> full_disk_problems(const fs::path& dir, const Result& r,
                                            const std::map<fs::path, std::string>& old_files,
                                            const std::map<fs::path, std::string>& new_files) {
  std::vector<std::string> problems;
  if (r.status == 0) problems.push_back("succeeded on a full disk");
  if (r.status >= 128) problems.push_back("crashed (status " + std::to_string(r.status) + ")");
  if (r.status > 0 && r.status < 128) {
    const std::string line = error_line(r.log);
    if (line.empty())
      problems.push_back("no \"occ: error:\" line");
    else if (line.rfind(dir.string() + "/", 0) != 0 || line.find(": ") == std::string::npos)
      problems.push_back("the error does not name the file it was writing: " + line);
    else if (is_temporary(line.substr(0, line.find(": "))))
      problems.push_back("the error names a temporary, not the user's file: " + line);
    else if (line.find("No space left on device") == std::string::npos &&
             line.find("File too large") == std::string::npos)
      problems.push_back("the error does not say the disk is full: " + line);
  }
  const auto now = snapshot(dir);
  for (const auto& [path, bytes] : old_files)
    if (!now.count(path)) problems.push_back("removed the earlier " + path.string());
  for (const std::string& p : partial_files(dir, old_files, new_files))
    if (p.rfind((dir / "filler").string() + " ", 0) != 0) problems.push_back("left a partial " + p);
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (is_temporary(e.path())) problems.push_back("left its temporary " + e.path().string());
  return problems;
}

// One command on each full disk: its old output, its uninterrupted new output on an empty disk
// (the reference, and the size of the fault), then the old output again and the new run on a disk
// with room for half of it.
std::vector<std::string> run_on_full_disks(const std::vector<FullDisk>& disks, const fs::path& exe,
                                           const std::function<Writer(const fs::path&)>& writer) {
  std::vector<std::string> all;
  for (const FullDisk& disk : disks) {
    clear(disk.dir);
    const Writer w = writer(disk.dir);
    const std::string& name = w.name;
    const fs::path& out = w.out;
    const std::vector<std::string>&old_args = w.old_args, &new_args = w.new_args;
    const Result old_run = run_program(exe, old_args);
    EXPECT_EQ(old_run.status, 0) << name << ": " << old_run.log;
    const auto old_files = snapshot(out);
    const Result ref = run_program(exe, new_args);
    EXPECT_EQ(ref.status, 0) << name << ": " << ref.log;
    const auto new_files = snapshot(out);
    if (old_run.status != 0 || ref.status != 0 || new_files.empty()) {
      all.push_back(disk.name + ": no reference output");
      continue;
    }
    clear(disk.dir);
    for (const auto& [path, bytes] : old_files) occ::write_text_atomic(path, bytes);
    std::function<void()> child;
    uint64_t room = 0;
    if (disk.tmpfs) {
      // Half the largest file: files written before it may free their old versions' space.
      room = std::max<uint64_t>(4096, total_bytes(new_files, true) / 2);
      fill(disk, room);
    } else {
      room = std::max<uint64_t>(1, total_bytes(new_files, true) / 2);
      child = [room] {
        ::signal(SIGXFSZ, SIG_IGN);
        rlimit r{rlim_t(room), rlim_t(room)};
        ::setrlimit(RLIMIT_FSIZE, &r);
      };
    }
    const Result r = run_program(exe, new_args, 0, child);
    const auto problems = full_disk_problems(disk.dir, r, old_files, new_files);
    for (const std::string& p : problems) all.push_back(disk.name + ": " + p + "\n" + r.log);
    std::printf("[ disk     ] %-5s %-12s room %8llu B (largest file %8llu B), status %d, %s\n",
                disk.name.c_str(), name.c_str(), (unsigned long long)room,
                (unsigned long long)total_bytes(new_files, true), r.status,
                problems.empty() ? "clean" : "PROBLEMS");
    // Where the file is under the disk's folder, only the part below it.
    std::string line = error_line(r.log);
    if (line.rfind(disk.dir.string(), 0) == 0) line = "..." + line.substr(disk.dir.string().size());
    std::printf("[ disk     ]   %s\n", line.c_str());
    clear(disk.dir);
  }
  return all;
}

void unmount(const std::vector<FullDisk>& disks) {
  for (const FullDisk& d : disks)
    if (d.tmpfs) ::umount(d.dir.c_str());
}

}  // namespace

// Every writer, with an earlier output in place, runs out of disk in the middle of its new output.
TEST(FaultInjection, FullDiskKeepsTheEarlierFileAndNamesTheFile) {
  const Fixture& f = fixture();
  const auto disks = full_disks(f.dir / "full");
  for (const std::string name : {"generate", "forecast", "eval", "video", "figure", "figure-pdf",
                                 "export-mesh", "tokenize", "reconstruct"}) {
    SCOPED_TRACE(name);
    const auto writer = [&](const fs::path& dir) {
      for (const Writer& w : writers(dir))
        if (w.name == name) return w;
      ADD_FAILURE() << "no writer " << name;
      return Writer{name, dir, {}, {}};
    };
    for (const std::string& p : run_on_full_disks(disks, kOcc, writer))
      ADD_FAILURE() << name << " " << p;
  }
  unmount(disks);
}

// The check above can fail: the probe writing under the final name is caught on either full disk
// (the earlier file is destroyed and a partial one left); through occ::AtomicFile it passes.
TEST(FaultInjection, TheFullDiskCheckCatchesAWriterThatWritesInPlace) {
  const fs::path root =
      fs::temp_directory_path() / ("occ_fault_disk_" + std::to_string(::getpid()));
  fs::remove_all(root);
  const auto disks = full_disks(root);
  for (const std::string mode : {"inplace", "atomic"}) {
    SCOPED_TRACE(mode);
    const auto writer = [&](const fs::path& dir) {
      const fs::path out = dir / "data.bin";
      // An earlier file of 64 kB, then 4 MiB.
      return Writer{"probe-" + mode,
                    out,
                    {"atomic", out.string(), "1", "1"},
                    {mode, out.string(), "2", "64"}};
    };
    const auto problems = run_on_full_disks(disks, FAULT_PROBE_WRITER, writer);
    if (mode == "atomic") {
      for (const std::string& p : problems) ADD_FAILURE() << p;
    } else {
      // Both disks catch it, and only for what it does wrong.
      EXPECT_GE(problems.size(), disks.size());
      for (const std::string& p : problems)
        EXPECT_TRUE(p.find("left a partial") != std::string::npos) << p;
    }
  }
  unmount(disks);
  fs::remove_all(root);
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
