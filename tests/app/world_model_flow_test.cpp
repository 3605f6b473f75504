// The world model's whole flow as a user runs it (docs/MODEL.md, "End to end"), on a small
// generated dataset and a one-layer decoder over the real 25 x 25 token grid: generate, tokenize,
// questions, captions, action bins, text tokenizer, stage 2, stage 3 from it, then forecast, eval,
// answer + eval --qa and ask. The text tokenizer runs in the occ-text-tokenizer child process of
// every torch command (SentencePiece never loads next to libtorch). Wrong inputs are errors that
// name the file.
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "scenes/atomic_file.h"

namespace {
namespace fs = std::filesystem;

const fs::path kBin = fs::path(OCC_BINARY_DIR) / "bin";
const std::string kOcc = (kBin / "occ").string();

// Runs `command` through the shell; returns its exit status, stdout + stderr in *output.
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

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

// A one-layer decoder for 25 x 25 scenes with the vocabulary the inputs below build
// (language/vocabulary.h): 400 text pieces (bos 1, eos 2), 512 scene codes, 2 x 256 action bins,
// the 9 specials, 625 queries.
const char* kConfig = R"({"name": "wm-flow-test", "vocab_size": 2058,
  "dim": 32, "layers": 1, "heads": 2, "kv_heads": 1, "ffn_dim": 64, "max_positions": 16384,
  "init_std": 0.02, "scene_tokens_x": 25, "scene_tokens_y": 25, "attention_chunk": 512,
  "vocab": {"text_tokens": 400, "scene_begin": 400, "scene_codes": 512,
            "action_begin": 912, "action_bins": 512, "bos": 1, "eos": 2,
            "occ_begin": 1424, "occ_end": 1425, "act_begin": 1426, "act_end": 1427,
            "query_begin": 1433}})";

// SentencePiece's protobuf-lite and libtorch cannot share a process: the torch plugin has neither
// the library nor its code; occ-text-tokenizer has it.
TEST(WorldModelFlow, TheTorchPluginHasNoSentencePiece) {
  const std::string plugin = (kBin / "occ-model-commands.so").string();
  const std::string server = (kBin / "occ-text-tokenizer").string();
  ASSERT_TRUE(fs::exists(plugin)) << plugin;
  std::string out;
  ASSERT_EQ(run("readelf -d " + plugin, &out), 0) << out;
  EXPECT_TRUE(contains(out, "libtorch")) << out;
  EXPECT_FALSE(contains(out, "sentencepiece")) << out;
  EXPECT_FALSE(contains(out, "protobuf-lite")) << out;
  ASSERT_EQ(run("nm -C " + plugin + " | grep -c 'sentencepiece::' || true", &out), 0) << out;
  EXPECT_EQ(std::stoi(out), 0) << out;
  ASSERT_EQ(run("nm -C " + server + " | grep -c 'sentencepiece::' || true", &out), 0) << out;
  EXPECT_GT(std::stoi(out), 0) << "occ-text-tokenizer should hold SentencePiece: " << out;
}

TEST(WorldModelFlow, FromAGeneratedDatasetToForecastsAndAnswers) {
  ASSERT_TRUE(fs::exists(kOcc)) << "occ not built at " << kOcc;
  const fs::path dir = fs::temp_directory_path() / ("occ_wm_flow_" + std::to_string(::getpid()));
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

  // The data: 2 scenes of 10 frames (1 train, 1 val), their tokens, questions, captions, bins
  // and a text tokenizer trained on that text.
  ASSERT_TRUE(ok("generate -o " + D + " -n 2 --frames 10 --seed 3 --val-ratio 0.5 -q"));
  ASSERT_TRUE(ok("tokenize " + D + " -o " + D + "/tokens -q"));
  ASSERT_TRUE(ok("qa-generate " + D + " --split train -o " + D + "/qa.json -q"));
  ASSERT_TRUE(ok("qa-generate " + D + " --split val -k 1 -o " + D + "/qa-val.json -q"));
  ASSERT_TRUE(ok("caption " + D + " --truth -o " + D + "/captions.jsonl -q"));
  ASSERT_TRUE(ok("actions fit " + D + " -o " + D + "/actions.json"));
  ASSERT_TRUE(ok("train text-tokenizer --captions " + D + "/captions.jsonl --questions " + D +
                 "/qa.json --vocab-size 400 -o " + D + "/text.model"));
  occ::write_text_atomic(dir / "wm-flow-test.json", kConfig);
  const std::string config = (dir / "wm-flow-test.json").string();

  // wm-default states 1000 text pieces: this data's 400 do not fit, and the error says where.
  EXPECT_EQ(
      run(kOcc + " train world-model " + D + " -o " + (dir / "bad").string() + " --actions " + D +
              "/actions.json --text-tokenizer " + D + "/text.model --history 2 --steps 1 -q",
          &out),
      1);
  EXPECT_TRUE(
      contains(out,
               "wm-default.json: does not fit the data's vocabulary: vocab_size is 2658 in the "
               "config, 2058 for the data"))
      << out;
  EXPECT_FALSE(fs::exists(dir / "bad" / "checkpoint.safetensors"));

  // Stage 2: 4 steps, validated on one held-out sample at the end.
  ASSERT_TRUE(ok(
      "train world-model " + D + " -o " + RUN + " --stage pretrain --config " + config +
      " --actions " + D + "/actions.json --text-tokenizer " + D +
      "/text.model --history 2 --steps 4 --warmup 1 --lr 3e-3 --val-every 4 --val-samples 1 -q"));
  EXPECT_TRUE(contains(out, "trained 4 steps")) << out;
  EXPECT_TRUE(contains(out, "last validation: forecast mIoU")) << out;
  for (const char* f : {"checkpoint.safetensors", "checkpoint.optim.safetensors",
                        "world_model.safetensors", "actions.json", "text.model"})
    EXPECT_TRUE(fs::exists(fs::path(RUN) / f)) << f;

  // Stage 3 from it: LoRA on the planning prompts and the questions; the run's inputs and its
  // history come from the stage-2 run.
  ASSERT_TRUE(ok("train world-model " + D + " -o " + RUN3 + " --stage instruct --from " + RUN +
                 " --questions " + D + "/qa.json --steps 3 --warmup 1 --lr 1e-2 --val-every 0 -q"));
  EXPECT_TRUE(contains(out, "trained 3 steps")) << out;
  for (const char* f :
       {"lora.safetensors", "world_model.safetensors", "actions.json", "text.model"})
    EXPECT_TRUE(fs::exists(fs::path(RUN3) / f)) << f;

  // Forecast the val split with scene queries, and score it like any forecast folder.
  const std::string W = RUN3 + "/world_model.safetensors";
  ASSERT_TRUE(ok("forecast --method occllama -q --weights " + W + " --data " + D +
                 " --split val -o " + (dir / "fc").string()));
  EXPECT_TRUE(contains(out, "wrote 3 forecasts"))
      << out;  // 10 frames, history 2 + 6: frames 1 .. 3
  const nlohmann::json manifest =
      nlohmann::json::parse(occ::read_file(dir / "fc" / "forecast.json"));
  EXPECT_EQ(manifest.at("method"), "occllama");
  EXPECT_EQ(manifest.at("history_frames"), 2);
  ASSERT_TRUE(ok("eval --data " + D + " -f " + (dir / "fc").string() + " -o " +
                 (dir / "ev").string() + " -q"));
  // Planning without scene prediction (the paper's Ours-O-dagger) writes the same layout.
  ASSERT_TRUE(ok("forecast --method occllama -q --no-scene-prediction --weights " + W + " --data " +
                 D + " --split val -o " + (dir / "fc-o").string()));

  // Questions: a batch for occ eval --qa, and one asked directly.
  ASSERT_TRUE(ok("answer -q --data " + D + " --questions " + D + "/qa-val.json -w " + W +
                 " --max-tokens 6 -o " + (dir / "answers.json").string()));
  const nlohmann::json answers = nlohmann::json::parse(occ::read_file(dir / "answers.json"));
  ASSERT_TRUE(answers.at("predictions").is_array());
  EXPECT_GT(answers.at("predictions").size(), 0u);
  ASSERT_TRUE(ok("eval --data " + D + " --qa " + D + "/qa-val.json --qa-answers " +
                 (dir / "answers.json").string() + " -o " + (dir / "ev-qa").string() + " -q"));
  const std::string scene = fs::directory_iterator(fs::path(D) / "gts")->path().filename().string();
  ASSERT_TRUE(
      ok("ask " + D + ":" + scene + ":0 \"How many cars are there?\" -w " + W + " --max-tokens 4"));
  EXPECT_FALSE(out.empty());

  // Weights next to another text tokenizer: the error names the weights file.
  ASSERT_TRUE(ok("train text-tokenizer --captions " + D + "/captions.jsonl --vocab-size 360 -o " +
                 (dir / "other.model").string()));
  EXPECT_EQ(run(kOcc + " answer -q --data " + D + " --questions " + D + "/qa-val.json -w " + W +
                    " --text-tokenizer " + (dir / "other.model").string() + " -o " +
                    (dir / "a2.json").string(),
                &out),
            1);
  EXPECT_TRUE(contains(out, W + ": was trained with another vocabulary")) << out;
  fs::remove_all(dir);
}

}  // namespace
