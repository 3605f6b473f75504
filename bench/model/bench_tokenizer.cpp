// Tokenizer speed on the real Occ3D frame: encode, decode and one training step (batch 1) for the
// default and paper configs, with the process's peak RSS. The default config runs with the shipped
// weights: how many voxels the class head sees depends on what the voxel head predicts, and a
// fresh network calls about half of all voxels occupied. The paper config has no shipped weights
// and runs freshly initialised (its decode figure is an upper bound).
//   bench_model --benchmark_filter=default   (the paper config takes minutes per iteration)
// Wall-clock time (UseRealTime): the work runs on the intra-op threads, not the main thread.
#include <sys/resource.h>

#include <benchmark/benchmark.h>
#include <torch/optim/adamw.h>

#include <filesystem>

#include "model/internal/tokenizer_net.h"
#include "model/thread_environment.h"
#include "scenes/occ3d_io.h"

using namespace occ;
using namespace occ::model;

namespace {

const OccupancyGrid& real_frame() {
  static const OccupancyGrid g =
      read_labels_npz(std::filesystem::path(OCC_SHARED_DIR) / "data/occ3d_sample/labels.npz");
  return g;
}

double peak_rss_mib() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_maxrss) / 1024.0;
}

TokenizerNet make_net(const std::string& config) {
  if (config == "default")
    return load_tokenizer_weights(read_safetensors(default_tokenizer_weights()),
                                  default_tokenizer_weights().string());
  return TokenizerNet(load_tokenizer_config(config));
}

struct Fixture {
  explicit Fixture(const std::string& config) : net(make_net(config)) {
    configure_torch_threads();
    net->eval();
    batch = make_voxel_batch({&real_frame()}, net->config);
  }
  TokenizerNet net;
  VoxelBatch batch;
};

void BM_Encode(benchmark::State& state, const std::string& config) {
  Fixture f(config);
  torch::NoGradGuard ng;
  for (auto _ : state) {
    VoxelBatch b = make_voxel_batch({&real_frame()}, f.net->config);
    auto idx = f.net->quantizer(f.net->encoder(b)).indices;
    benchmark::DoNotOptimize(idx.data_ptr());
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["peak_rss_MiB"] = peak_rss_mib();
  state.counters["params_M"] = double(f.net->parameter_count()) / 1e6;
}

void BM_Decode(benchmark::State& state, const std::string& config) {
  Fixture f(config);
  torch::NoGradGuard ng;
  auto idx = f.net->quantizer(f.net->encoder(f.batch)).indices;
  for (auto _ : state) {
    auto labels = decode_tokens(f.net, idx);
    benchmark::DoNotOptimize(labels.data_ptr());
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["peak_rss_MiB"] = peak_rss_mib();
}

void BM_TrainStep(benchmark::State& state, const std::string& config) {
  Fixture f(config);
  f.net->train();
  torch::optim::AdamW opt(f.net->parameters(), torch::optim::AdamWOptions(1e-4));
  for (auto _ : state) {
    ForwardOut out = forward_net(f.net, f.batch);
    LossTerms loss = tokenizer_loss(f.net, f.batch, out);
    opt.zero_grad();
    loss.total.backward();
    opt.step();
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["peak_rss_MiB"] = peak_rss_mib();
}

}  // namespace

BENCHMARK_CAPTURE(BM_Encode, default, std::string("default"))
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(3);
BENCHMARK_CAPTURE(BM_Decode, default, std::string("default"))
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(3);
BENCHMARK_CAPTURE(BM_TrainStep, default, std::string("default"))
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(5);
BENCHMARK_CAPTURE(BM_Encode, paper, std::string("paper"))
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3);
BENCHMARK_CAPTURE(BM_Decode, paper, std::string("paper"))
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3);
BENCHMARK_CAPTURE(BM_TrainStep, paper, std::string("paper"))
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(2);
BENCHMARK_CAPTURE(BM_Encode, paper_qa, std::string("paper-qa"))
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3);
BENCHMARK_CAPTURE(BM_Decode, paper_qa, std::string("paper-qa"))
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3);
BENCHMARK_CAPTURE(BM_TrainStep, paper_qa, std::string("paper-qa"))
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(2);

// The thread-pool settings `occ` uses (model/thread_environment.h; re-executes once). For the
// libraries' defaults: OMP_WAIT_POLICY=ACTIVE OPENBLAS_THREAD_TIMEOUT=28 bench_model.
int main(int argc, char** argv) {
  occ::model::ensure_thread_environment();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
