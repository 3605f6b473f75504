// World-model speed for the wm-default config (fresh weights: the cost does not depend on them):
//   forward      one pass over 10 or 11 frames `<occ> 625 scene tokens </occ> <act> 2 bins </act>`
//   train step   forward + cross-entropy over every position + backward + AdamW, fp32 and bf16
//                autocast, 10 frames (the probe) and the training layout of a forecast
//                sample: 5 history + 6 future frames, each future scene after its query block
//   forecast     5 fed history frames, then 6 scenes predicted, by scene queries (Algorithm 1)
//                or token by token, with the action tokens between them fed (the tokenizer's
//                decode is not included: it is bench_model's)
// Wall-clock time (UseRealTime): the work runs on the intra-op threads. For the measured figures
// run with OPENBLAS_CORETYPE unset (the environment's Haswell setting halves fp32 matmuls):
//   env -u OPENBLAS_CORETYPE build/bin/bench_world_model
#include <sys/resource.h>

#include <benchmark/benchmark.h>
#include <torch/optim/adamw.h>
#include <torch/torch.h>

#include "model/internal/llama_net.h"
#include "model/internal/tokenizer_net.h"
#include "model/internal/training_loop.h"
#include "model/thread_environment.h"
#include "model/world_model.h"

using namespace occ::model;

namespace {

double peak_rss_mib() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_maxrss) / 1024.0;
}

const WorldModelConfig& config() {
  static const WorldModelConfig c = load_world_model_config("wm-default");
  return c;
}

std::vector<int32_t> scene_ids(int frame) {
  const WorldModelConfig& c = config();
  std::vector<int32_t> ids(size_t(c.tokens_per_scene()));
  for (size_t i = 0; i < ids.size(); ++i)
    ids[i] = c.vocab.scene_begin + int32_t((i * 37 + size_t(frame) * 11) % 512);
  return ids;
}

std::vector<int32_t> action(int frame) {
  const auto& v = config().vocab;
  return {v.act_begin, v.action_begin + frame % 7, v.action_begin + 100 + frame % 5, v.act_end};
}

// `frames` frames; the last `predicted` of them carry a query block before their scene.
TokenSequence training_sequence(int frames, int predicted) {
  const auto& v = config().vocab;
  TokenSequence s;
  s.append(v.bos);
  for (int f = 0; f < frames; ++f) {
    s.append(v.occ_begin);
    if (f >= frames - predicted) s.append_queries(v.query_begin, config().tokens_per_scene());
    s.append_scene(scene_ids(f));
    s.append(v.occ_end);
    s.append(action(f));
  }
  return s;
}

void BM_Forward(benchmark::State& state, int frames) {
  configure_torch_threads();
  const WorldModel model = WorldModel::create(config());
  const TokenSequence s = training_sequence(frames, 0);
  for (auto _ : state) benchmark::DoNotOptimize(model.forward_logits(s).values.data());
  state.counters["tokens"] = double(s.size());
  state.counters["tokens_per_s"] =
      benchmark::Counter(double(s.size()), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["peak_rss_MiB"] = peak_rss_mib();
}

void BM_TrainStep(benchmark::State& state, int frames, int predicted, bool bf16) {
  configure_torch_threads();
  LlamaNet net(config());
  net->train();
  torch::optim::AdamW opt(net->parameters(), torch::optim::AdamWOptions(1e-4));
  const TokenSequence s = training_sequence(frames, predicted);
  const auto ids = make_ids({&s}, torch::kCPU);
  const auto layout = make_layout({&s}, torch::kCPU);
  const auto targets = ids.roll(-1, 1);  // stands in for the real targets: same cost
  for (auto _ : state) {
    torch::Tensor loss;
    {
      CpuAutocast autocast(bf16);
      const auto logits = net->forward(ids, layout);  // (1, T, V) float32
      loss = torch::nn::functional::cross_entropy(logits.reshape({-1, config().vocab_size}),
                                                  targets.reshape({-1}));
    }
    opt.zero_grad();
    loss.backward();
    opt.step();
  }
  state.counters["tokens"] = double(s.size());
  state.counters["tokens_per_s"] =
      benchmark::Counter(double(s.size()), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["peak_rss_MiB"] = peak_rss_mib();
}

void BM_Forecast(benchmark::State& state, SceneGeneration mode) {
  configure_torch_threads();
  const WorldModel model = WorldModel::create(config());
  const auto& v = config().vocab;
  for (auto _ : state) {
    TokenSequence prompt;
    prompt.append(v.bos);
    for (int f = 0; f < 5; ++f) {
      prompt.append(v.occ_begin);
      prompt.append_scene(scene_ids(f));
      prompt.append(v.occ_end);
      prompt.append(action(f));
    }
    Generation g = model.start(prompt);
    Sampler greedy;
    for (int f = 5; f < 11; ++f) {
      g.feed({v.occ_begin});
      benchmark::DoNotOptimize(g.predict_scene(mode, greedy).data());
      g.feed({v.occ_end});
      g.feed(action(f));
    }
  }
  state.counters["peak_rss_MiB"] = peak_rss_mib();
}

}  // namespace

BENCHMARK_CAPTURE(BM_Forward, default_10_frames, 10)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3);
BENCHMARK_CAPTURE(BM_Forward, default_11_frames, 11)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3);
BENCHMARK_CAPTURE(BM_TrainStep, default_10_frames_fp32, 10, 0, false)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3);
BENCHMARK_CAPTURE(BM_TrainStep, default_10_frames_bf16, 10, 0, true)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3);
BENCHMARK_CAPTURE(BM_TrainStep, default_5_plus_6_queries_fp32, 11, 6, false)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3);
BENCHMARK_CAPTURE(BM_TrainStep, default_5_plus_6_queries_bf16, 11, 6, true)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3);
BENCHMARK_CAPTURE(BM_Forecast, default_6_scenes_queries, SceneGeneration::Queries)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3);
BENCHMARK_CAPTURE(BM_Forecast, default_6_scenes_tokens, SceneGeneration::Tokens)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1);

// The thread-pool settings `occ` uses (model/thread_environment.h; re-executes once).
int main(int argc, char** argv) {
  occ::model::ensure_thread_environment();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
