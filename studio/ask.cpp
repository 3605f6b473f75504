#include "studio/ask.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "scenes/error.h"

extern char** environ;

namespace occ::studio {
namespace fs = std::filesystem;
namespace {

std::string trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\r\n");
  if (a == std::string::npos) return "";
  const size_t b = s.find_last_not_of(" \t\r\n");
  return s.substr(a, b - a + 1);
}

// The last non-empty line (the error occ printed), else "".
std::string last_line(const std::string& s) {
  const std::string t = trim(s);
  const size_t nl = t.rfind('\n');
  return nl == std::string::npos ? t : t.substr(nl + 1);
}

}  // namespace

WorldModelSetup resolve_world_model(const fs::path& occ, const std::string& run_or_weights,
                                    const std::string& actions, const std::string& text_tokenizer,
                                    const std::string& tokens) {
  WorldModelSetup s;
  s.occ = occ;
  fs::path w = run_or_weights;
  if (fs::is_directory(w)) w /= "world_model.safetensors";
  if (!fs::is_regular_file(w))
    throw Error(w.string(),
                "no world-model weights here (give a run folder or its "
                "world_model.safetensors)");
  s.weights = w.string();
  auto check = [&](const std::string& given, const char* beside) {
    const fs::path p = given.empty() ? w.parent_path() / beside : fs::path(given);
    if (!fs::exists(p))
      throw Error(p.string(), given.empty() ? std::string("missing beside the weights (give it "
                                                          "with --actions / --text-tokenizer)")
                                            : std::string("does not exist"));
    return given;
  };
  s.actions = check(actions, "actions.json");
  s.text_tokenizer = check(text_tokenizer, "text.model");
  s.tokens = tokens;
  return s;
}

std::vector<std::string> ask_arguments(const WorldModelSetup& setup, const std::string& sample,
                                       const std::string& question) {
  std::vector<std::string> a{"ask", sample, question, "-w", setup.weights};
  if (!setup.actions.empty()) a.insert(a.end(), {"--actions", setup.actions});
  if (!setup.text_tokenizer.empty()) a.insert(a.end(), {"--text-tokenizer", setup.text_tokenizer});
  if (!setup.tokens.empty()) a.insert(a.end(), {"--tokens", setup.tokens});
  return a;
}

int run_child(const fs::path& executable, const std::vector<std::string>& arguments,
              std::string* out, std::string* err, const std::atomic<bool>* cancel) {
  out->clear();
  err->clear();
  int po[2], pe[2];
  if (::pipe2(po, O_CLOEXEC) != 0) return -1;
  if (::pipe2(pe, O_CLOEXEC) != 0) {
    ::close(po[0]);
    ::close(po[1]);
    return -1;
  }
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, po[1], 1);
  posix_spawn_file_actions_adddup2(&fa, pe[1], 2);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  std::vector<std::string> argv_s{executable.string()};
  argv_s.insert(argv_s.end(), arguments.begin(), arguments.end());
  std::vector<char*> argv;
  for (std::string& s : argv_s) argv.push_back(s.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, argv_s[0].c_str(), &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  ::close(po[1]);
  ::close(pe[1]);
  if (rc != 0) {
    ::close(po[0]);
    ::close(pe[0]);
    *err = "cannot run " + argv_s[0] + ": " + std::strerror(rc);
    return -1;
  }
  pollfd fds[2] = {{po[0], POLLIN, 0}, {pe[0], POLLIN, 0}};
  std::string* sinks[2] = {out, err};
  int open = 2;
  bool killed = false;
  while (open > 0) {
    if (cancel && cancel->load() && !killed) {
      ::kill(pid, SIGTERM);
      killed = true;
    }
    const int n = ::poll(fds, 2, 200);
    if (n < 0 && errno != EINTR) break;
    for (int i = 0; i < 2; ++i) {
      if (fds[i].fd < 0 || !(fds[i].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      char buf[4096];
      const ssize_t k = ::read(fds[i].fd, buf, sizeof buf);
      if (k > 0) {
        sinks[i]->append(buf, size_t(k));
      } else if (k == 0 || errno != EINTR) {
        ::close(fds[i].fd);
        fds[i].fd = -1;
        --open;
      }
    }
  }
  for (pollfd& f : fds)
    if (f.fd >= 0) ::close(f.fd);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

AskWorker::AskWorker(fs::path occ, std::function<void()> wake)
    : occ_(std::move(occ)),
      wake_(std::move(wake)),
      worker_([this](AskTicket& t, const std::atomic<bool>& cancel) { handle(t, cancel); }) {}

std::shared_ptr<AskTicket> AskWorker::submit(std::string sample, std::string question,
                                             std::vector<std::string> arguments) {
  auto t = std::make_shared<AskTicket>();
  t->sample = std::move(sample);
  t->question = std::move(question);
  t->arguments = std::move(arguments);
  worker_.submit(t);
  return t;
}

void AskWorker::handle(AskTicket& t, const std::atomic<bool>& cancel) {
  std::string out, err;
  const int rc = run_child(occ_, t.arguments, &out, &err, &cancel);
  if (rc == 0 && !trim(out).empty()) {
    t.answer = trim(out);
  } else {
    const std::string why = last_line(err);
    t.error = "occ ask " + std::string(rc == 0 ? "gave no answer" : "failed") +
              (why.empty() ? "" : ": " + why);
  }
  t.finished.store(true);
  t.changed.store(true);
  wake_();
}

}  // namespace occ::studio
