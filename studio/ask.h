// The studio's "Ask" panel backend: a question about the frame on screen goes to the world model
// as `occ ask DATASET:SCENE:FRAME QUESTION -w WEIGHTS ...`, run as a child process of the occ
// executable on a background thread. The model (libtorch, in the occ-model-commands plugin) is
// never loaded into the studio process.
#pragma once

#include <atomic>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "studio/ticket_worker.h"

namespace occ::studio {

// What `occ ask` needs besides the frame and the question.
struct WorldModelSetup {
  std::filesystem::path occ;   // the occ executable the child runs
  std::string weights;         // world_model.safetensors
  std::string actions;         // "" = beside the weights (occ ask's default)
  std::string text_tokenizer;  // "" = beside the weights
  std::string tokens;          // "" = DATA/tokens
};

// `run_or_weights` is a run folder (its world_model.safetensors) or a weights file; the actions
// and text tokenizer default to the files beside the weights, as occ ask finds them. Throws
// occ::Error naming the path when the weights, actions.json or text.model is missing.
WorldModelSetup resolve_world_model(const std::filesystem::path& occ,
                                    const std::string& run_or_weights, const std::string& actions,
                                    const std::string& text_tokenizer, const std::string& tokens);

// The occ arguments (without the executable) that ask `question` about `sample`
// (DATASET_DIR:SCENE:FRAME).
std::vector<std::string> ask_arguments(const WorldModelSetup& setup, const std::string& sample,
                                       const std::string& question);

// One question in flight or answered.
struct AskTicket {
  std::string sample, question;
  std::vector<std::string> arguments;  // occ's
  std::atomic<bool> finished{false};
  std::atomic<bool> changed{true};
  std::string answer;  // the child's stdout, trimmed (set before `finished`)
  std::string error;   // set before `finished` when the child failed (its stderr's last line)
};

// Runs `executable arguments...`; returns its exit status (-1: could not start or killed), its
// stdout in *out and stderr in *err. `cancel` kills the child (SIGTERM) when it becomes true.
int run_child(const std::filesystem::path& executable, const std::vector<std::string>& arguments,
              std::string* out, std::string* err, const std::atomic<bool>* cancel);

// One worker thread, questions in order; wake() when one is answered.
class AskWorker {
 public:
  AskWorker(std::filesystem::path occ, std::function<void()> wake);
  // Destroying it kills the running child, drops the queued questions and joins (TicketWorker).

  std::shared_ptr<AskTicket> submit(std::string sample, std::string question,
                                    std::vector<std::string> arguments);

 private:
  void handle(AskTicket& t, const std::atomic<bool>& cancel);

  std::filesystem::path occ_;
  std::function<void()> wake_;
  TicketWorker<AskTicket> worker_;  // last: its thread uses the members above
};

}  // namespace occ::studio
