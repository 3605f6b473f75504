// The Ask window's backend against a real (tiny) world model: the data and two short training
// stages as tests/app/world_model_flow_test.cpp makes them, then questions through AskWorker,
// which runs `occ ask` as a child of the real occ executable (libtorch stays in that child).
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "scenes/atomic_file.h"
#include "scenes/error.h"
#include "studio/ask.h"

namespace occ::studio {
namespace {
namespace fs = std::filesystem;

const std::string kOcc = OCC_EXECUTABLE;

int run(const std::string& command, std::string* output) {
  output->clear();
  std::FILE* p = ::popen((command + " 2>&1").c_str(), "r");
  if (!p) return -1;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) output->append(buf, n);
  const int status = ::pclose(p);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// The flow test's one-layer decoder for 25 x 25 scenes and a 400-piece text vocabulary.
const char* kConfig = R"({"name": "wm-ask-test", "vocab_size": 2058,
  "dim": 32, "layers": 1, "heads": 2, "kv_heads": 1, "ffn_dim": 64, "max_positions": 16384,
  "init_std": 0.02, "scene_tokens_x": 25, "scene_tokens_y": 25, "attention_chunk": 512,
  "vocab": {"text_tokens": 400, "scene_begin": 400, "scene_codes": 512,
            "action_begin": 912, "action_bins": 512, "bos": 1, "eos": 2,
            "occ_begin": 1424, "occ_end": 1425, "act_begin": 1426, "act_end": 1427,
            "query_begin": 1433}})";

bool wait(const std::shared_ptr<AskTicket>& t) {
  for (int i = 0; i < 1200 && !t->finished.load(); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  return t->finished.load();
}

TEST(StudioAskWorldModel, ARealTinyWorldModelAnswersTheFrameOnScreen) {
  ASSERT_TRUE(fs::exists(kOcc)) << kOcc;
  const fs::path dir =
      fs::temp_directory_path() / ("occ_studio_ask_wm_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string D = (dir / "d").string(), RUN = (dir / "run").string(),
                    RUN3 = (dir / "run3").string();
  std::string out;
  auto ok = [&](const std::string& args) {
    const int rc = run(kOcc + " " + args, &out);
    EXPECT_EQ(rc, 0) << "occ " << args << "\n" << out;
    return rc == 0;
  };
  ASSERT_TRUE(ok("generate -o " + D + " -n 2 --frames 10 --seed 3 --val-ratio 0.5 -q"));
  ASSERT_TRUE(ok("tokenize " + D + " -o " + D + "/tokens -q"));
  ASSERT_TRUE(ok("qa-generate " + D + " --split train -o " + D + "/qa.json -q"));
  ASSERT_TRUE(ok("caption " + D + " --truth -o " + D + "/captions.jsonl -q"));
  ASSERT_TRUE(ok("actions fit " + D + " -o " + D + "/actions.json"));
  ASSERT_TRUE(ok("train text-tokenizer --captions " + D + "/captions.jsonl --questions " + D +
                 "/qa.json --vocab-size 400 -o " + D + "/text.model"));
  write_text_atomic(dir / "wm-ask-test.json", kConfig);
  ASSERT_TRUE(ok("train world-model " + D + " -o " + RUN + " --stage pretrain --config " +
                 (dir / "wm-ask-test.json").string() + " --actions " + D +
                 "/actions.json --text-tokenizer " + D +
                 "/text.model --history 2 --steps 2 --warmup 1 --lr 3e-3 --val-every 100 -q"));
  ASSERT_TRUE(ok("train world-model " + D + " -o " + RUN3 + " --stage instruct --from " + RUN +
                 " --questions " + D + "/qa.json --steps 2 -q"));

  // --world-model RUN3 as occ studio resolves it: the run folder's weights, its actions and
  // text tokenizer found by occ ask beside them.
  const WorldModelSetup wm = resolve_world_model(kOcc, RUN3, "", "", "");
  EXPECT_EQ(wm.weights, (fs::path(RUN3) / "world_model.safetensors").string());
  AskWorker worker(kOcc, []() {});
  const std::string sample = D + ":scene-0000:3";
  auto t = worker.submit(sample, "How many cars are there?",
                         ask_arguments(wm, sample, "How many cars are there?"));
  ASSERT_TRUE(wait(t)) << "occ ask did not finish in 120 s";
  EXPECT_EQ(t->error, "");
  EXPECT_FALSE(t->answer.empty());
  EXPECT_EQ(t->answer.find('\n'), std::string::npos) << t->answer;
  // The same question from the command line gives the same (greedy) answer.
  ASSERT_TRUE(ok("ask " + sample + " 'How many cars are there?' -w " + wm.weights));
  EXPECT_EQ(out.substr(0, out.find_last_not_of("\n") + 1), t->answer);

  // A failing child is an error in the ticket that says why, not a crash.
  const std::string missing = D + ":no-such-scene:0";
  auto bad = worker.submit(missing, "q", ask_arguments(wm, missing, "q"));
  ASSERT_TRUE(wait(bad));
  EXPECT_EQ(bad->answer, "");
  EXPECT_NE(bad->error.find("occ ask failed"), std::string::npos) << bad->error;
  EXPECT_NE(bad->error.find("no-such-scene"), std::string::npos) << bad->error;

  // occ studio checks --world-model before it serves.
  EXPECT_EQ(run(kOcc + " studio " + D + " --world-model " + (dir / "nope").string(), &out), 1);
  EXPECT_NE(out.find("no world-model weights"), std::string::npos) << out;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace occ::studio
