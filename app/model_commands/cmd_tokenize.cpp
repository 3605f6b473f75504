// occ tokenize: occupancy frames -> scene tokens with the trained tokenizer (a frame's .npy, or
// a dataset-wide token cache for the world model).
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>

#include <unistd.h>

#include <CLI/CLI.hpp>

#include "app/commands.h"
#include "model/token_io.h"
#include "model/tokenizer.h"
#include "scenes/error.h"
#include "scenes/occ3d_io.h"

namespace occ::app {
namespace {
namespace fs = std::filesystem;

struct TokenizeArgs {
  std::string input, out, weights, split;
  int batch = 4;
  bool quiet = false;
};

void run_tokenize(const TokenizeArgs& args) {
  const fs::path weights = args.weights.empty() ? model::default_tokenizer_weights() : fs::path(args.weights);
  const model::SceneTokenizer tok = model::SceneTokenizer::load(weights);
  const fs::path in = args.input;
  if (!fs::is_directory(in)) {
    const OccupancyGrid grid = read_labels_npz(in);
    const model::TokenGrid t = tok.encode(grid);
    model::write_token_npy(args.out, t, tok.codebook_size());
    std::printf("%s -> %s (%d x %d tokens, codebook %d, %s)\n", in.string().c_str(), args.out.c_str(), t.height,
                t.width, tok.codebook_size(), tok.codebook_size() <= 32768 ? "int16" : "int32");
    return;
  }
  // A dataset: every frame of the chosen split (or all scenes) into one token cache.
  const Dataset ds = read_dataset(in);
  std::vector<std::pair<const Scene*, const Frame*>> frames;
  if (args.split.empty()) {
    for (const Scene& s : ds.scenes)
      for (const Frame& f : s.frames) frames.push_back({&s, &f});
  } else {
    for (const Scene* s : ds.split(args.split))
      for (const Frame& f : s->frames) frames.push_back({s, &f});
  }
  model::TokenCache cache;
  cache.height = tok.config().tokens_x();
  cache.width = tok.config().tokens_y();
  cache.codebook_size = tok.codebook_size();
  cache.tokenizer = weights.string();
  auto step = tok.metadata().find("step");
  cache.tokenizer_step = step == tok.metadata().end() ? "" : step->second;
  // A redrawn progress line only on a terminal; logs get the summary line.
  const bool show_progress = !args.quiet && isatty(fileno(stderr));
  const auto start = std::chrono::steady_clock::now();
  const int batch = std::max(1, args.batch);
  for (size_t i = 0; i < frames.size(); i += size_t(batch)) {
    std::vector<OccupancyGrid> grids;
    for (size_t k = i; k < std::min(frames.size(), i + size_t(batch)); ++k)
      grids.push_back(read_labels_npz(frame_labels_path(in, *frames[k].first, *frames[k].second)));
    std::vector<const OccupancyGrid*> ptrs;
    for (const auto& g : grids) ptrs.push_back(&g);
    const auto tokens = tok.encode(ptrs);
    for (size_t k = 0; k < tokens.size(); ++k) {
      cache.scenes.push_back(frames[i + k].first->name);
      cache.samples.push_back(frames[i + k].second->token);
      cache.codes.insert(cache.codes.end(), tokens[k].codes.begin(), tokens[k].codes.end());
    }
    if (show_progress) {
      const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const size_t done = cache.rows();
      const double fps = t > 0 ? done / t : 0;
      const int width = 30, fill = int(width * done / std::max<size_t>(1, frames.size()));
      std::fprintf(stderr, "\rtokenizing [%-*s] %zu/%zu frames, %.1f frames/s, ETA %.0f s ", width,
                   std::string(size_t(fill), '#').c_str(), done, frames.size(), fps,
                   fps > 0 ? (frames.size() - done) / fps : 0.0);
    }
  }
  if (show_progress) std::fputc('\n', stderr);
  fs::create_directories(args.out);
  model::write_token_cache(args.out, cache);
  std::printf("wrote %zu token grids (%d x %d, codebook %d) to %s/%s + %s\n", cache.rows(), cache.height, cache.width,
              cache.codebook_size, args.out.c_str(), model::kTokenCacheArray, model::kTokenCacheIndex);
}

}  // namespace

void add_tokenize_command(CLI::App& app) {
  auto args = std::make_shared<TokenizeArgs>();
  CLI::App* cmd = app.add_subcommand(
      "tokenize", "Encode occupancy into scene tokens: FRAME (labels.npz) -> .npy, or DATASET -> token cache folder");
  cmd->add_option("input", args->input, "A labels.npz frame, or a dataset root (occ_infos.json + gts/)")->required();
  cmd->add_option("--out,-o", args->out,
                  "Frame: the .npy to write (H/r x W/r, int16 for codebooks <= 32768, else int32). "
                  "Dataset: a folder for tokens.npy (N x H/r x W/r) + tokens.json (scene/sample per row)")
      ->required();
  cmd->add_option("--weights,-w", args->weights,
                  "Tokenizer weights (.safetensors from occ train tokenizer; default: the shipped " +
                      model::default_tokenizer_weights().string() + ")");
  cmd->add_option("--split", args->split, "Dataset: only this split (default: every scene)");
  cmd->add_option("--batch,-b", args->batch, "Frames encoded together")->capture_default_str();
  cmd->add_flag("--quiet,-q", args->quiet, "No progress bar");
  cmd->callback([args] { run_tokenize(*args); });
}

}  // namespace occ::app
