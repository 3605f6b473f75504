#include "language/text_tokenizer_process.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <thread>

#include <nlohmann/json.hpp>

#include "scenes/error.h"

extern char** environ;

namespace occ::language {
namespace fs = std::filesystem;
using nlohmann::json;

fs::path default_text_tokenizer_program() {
  if (const char* env = std::getenv("OCC_TEXT_TOKENIZER"); env && *env) return env;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return (ec ? fs::path(".") : exe.parent_path()) / "occ-text-tokenizer";
}

std::unique_ptr<TextTokenizerProcess> TextTokenizerProcess::start(const fs::path& model,
                                                                  fs::path program,
                                                                  double timeout_s) {
  if (program.empty()) program = default_text_tokenizer_program();
  const std::string prog = program.string();
  if (::access(prog.c_str(), X_OK) != 0)
    throw Error(prog,
                std::string("cannot run the text tokenizer (") + std::strerror(errno) +
                    "): build the occ target, or set OCC_TEXT_TOKENIZER to occ-text-tokenizer");
  if (!fs::exists(model)) throw Error(model.string(), "no such text tokenizer model");
  int sv[2];
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv) != 0)
    throw Error(prog, std::string("socketpair: ") + std::strerror(errno));
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, sv[1], 0);  // dup2 clears close-on-exec
  posix_spawn_file_actions_adddup2(&actions, sv[1], 1);
  const std::string model_arg = model.string();
  std::vector<std::string> args{prog, "--serve", model_arg};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  const int rc = ::posix_spawn(&pid, prog.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(sv[1]);
  if (rc != 0) {
    ::close(sv[0]);
    throw Error(prog, std::string("cannot start the text tokenizer: ") + std::strerror(rc));
  }
  std::unique_ptr<TextTokenizerProcess> p(new TextTokenizerProcess());
  p->program_ = program;
  p->model_ = model;
  p->pid_ = pid;
  p->fd_ = sv[0];
  p->timeout_s_ = timeout_s;
  std::lock_guard<std::mutex> lock(p->mutex_);
  const std::string line = p->read_line("starting");
  json j;
  try {
    j = json::parse(line);
  } catch (const std::exception&) {
    throw Error(prog, "is not a text tokenizer server (first line: " + line.substr(0, 80) + ")");
  }
  if (j.contains("error")) throw Error(model.string(), j.at("error").get<std::string>());
  if (!j.value("ready", false))
    throw Error(prog, "did not say it was ready: " + line.substr(0, 80));
  TextVocabularyInfo& i = p->info_;
  i.size = j.at("size").get<int>();
  i.bos = j.at("bos").get<int>();
  i.eos = j.at("eos").get<int>();
  i.unk = j.at("unk").get<int>();
  i.pad = j.at("pad").get<int>();
  i.fingerprint = j.at("fingerprint").get<std::string>();
  i.file = j.at("file").get<std::string>();
  return p;
}

TextTokenizerProcess::~TextTokenizerProcess() {
  if (fd_ >= 0) ::close(fd_);  // the child sees the end of its input and exits
  if (pid_ <= 0) return;
  int status = 0;
  for (int i = 0; i < 200; ++i) {  // up to 2 s
    const pid_t r = ::waitpid(pid_, &status, WNOHANG);
    if (r == pid_ || (r < 0 && errno != EINTR)) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ::kill(pid_, SIGKILL);
  ::waitpid(pid_, &status, 0);
}

void TextTokenizerProcess::child_failed(const char* doing) const {
  dead_ = true;
  if (pid_ > 0) {  // -1 once reaped: waitpid(-1) would reap any child of this process
    int status = 0;
    pid_t r = 0;
    for (int i = 0; i < 100 && r == 0; ++i) {  // it is exiting: give it up to 1 s
      r = ::waitpid(pid_, &status, WNOHANG);
      if (r == 0) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    if (r == pid_) {
      if (WIFEXITED(status))
        exit_how_ = "exited with status " + std::to_string(WEXITSTATUS(status));
      else if (WIFSIGNALED(status))
        exit_how_ = "was killed by signal " + std::to_string(WTERMSIG(status)) + " (" +
                    strsignal(WTERMSIG(status)) + ")";
      pid_ = -1;  // reaped
    }
  }
  const std::string how = exit_how_.empty() ? "closed its connection" : exit_how_;
  throw Error(program_.string(), std::string("the text tokenizer process (") + model_.string() +
                                     ") " + how + " while " + doing);
}

std::string TextTokenizerProcess::read_line(const char* doing) const {
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s_);
  for (;;) {
    const size_t nl = buffer_.find('\n');
    if (nl != std::string::npos) {
      std::string line = buffer_.substr(0, nl);
      buffer_.erase(0, nl + 1);
      return line;
    }
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                          deadline - std::chrono::steady_clock::now())
                          .count();
    if (left <= 0)
      throw Error(program_.string(), "the text tokenizer process did not answer within " +
                                         std::to_string(int(timeout_s_)) + " s while " + doing);
    pollfd p{fd_, POLLIN, 0};
    const int r = ::poll(&p, 1, int(std::min<long long>(left, 1000)));
    if (r < 0 && errno == EINTR) continue;
    if (r == 0) continue;
    char chunk[65536];
    const ssize_t n = ::recv(fd_, chunk, sizeof chunk, 0);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) child_failed(doing);
    buffer_.append(chunk, size_t(n));
  }
}

std::string TextTokenizerProcess::request(const std::string& line) const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (dead_) child_failed("answering an earlier request");
  const std::string out = line + "\n";
  size_t sent = 0;
  while (sent < out.size()) {
    // MSG_NOSIGNAL: a dead child is an error here, not SIGPIPE for the whole process.
    const ssize_t n = ::send(fd_, out.data() + sent, out.size() - sent, MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) child_failed("receiving a request");
    sent += size_t(n);
  }
  return read_line("answering a request");
}

namespace {
json parse_reply(const std::string& line, const std::string& program) {
  try {
    return json::parse(line);
  } catch (const std::exception&) {
    throw Error(program, "gave a reply that is not JSON: " + line.substr(0, 80));
  }
}
}  // namespace

std::vector<int> TextTokenizerProcess::encode(std::string_view text) const {
  const json reply = parse_reply(request(json{{"encode", std::string(text)}}.dump(
                                     -1, ' ', false, json::error_handler_t::replace)),
                                 program_.string());
  if (reply.contains("error")) throw Error(model_.string(), reply.at("error").get<std::string>());
  return reply.at("ids").get<std::vector<int>>();
}

std::string TextTokenizerProcess::decode(const std::vector<int>& ids) const {
  for (int id : ids)
    if (id < 0 || id >= info_.size)
      throw Error(model_.string(), "text id " + std::to_string(id) + " is outside [0, " +
                                       std::to_string(info_.size) + ")");
  const json reply = parse_reply(request(json{{"decode", ids}}.dump()), program_.string());
  if (reply.contains("error")) throw Error(model_.string(), reply.at("error").get<std::string>());
  return reply.at("text").get<std::string>();
}

}  // namespace occ::language
