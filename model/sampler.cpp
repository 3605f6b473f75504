// Sampler: greedy, temperature, top-k and top-p choice of one token from logits (world_model.h).
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "model/world_model.h"
#include "scenes/error.h"

namespace occ::model {

Sampler::Sampler(const SamplingOptions& options) : options_(options), rng_(options.seed) {
  if (!(options.temperature >= 0) || !std::isfinite(options.temperature))
    throw Error("sampling", "temperature must be a finite number >= 0, got " +
                                std::to_string(options.temperature));
  if (options.top_k < 0)
    throw Error("sampling", "top_k must be >= 0 (0 = all), got " + std::to_string(options.top_k));
  if (!(options.top_p > 0 && options.top_p <= 1))
    throw Error("sampling", "top_p must lie in (0, 1], got " + std::to_string(options.top_p));
}

int32_t Sampler::pick(const float* logits, int32_t begin, int32_t end) {
  if (end <= begin)
    throw Error("sampling",
                "empty id range [" + std::to_string(begin) + ", " + std::to_string(end) + ")");
  if (options_.temperature == 0) {
    int32_t best = begin;
    for (int32_t i = begin + 1; i < end; ++i)
      if (logits[i] > logits[best]) best = i;
    return best;
  }
  // Candidates sorted by logit, descending; ties keep the lower id first (stable).
  scratch_.clear();
  for (int32_t i = begin; i < end; ++i) scratch_.push_back({logits[i], i});
  size_t keep = scratch_.size();
  if (options_.top_k > 0) keep = std::min(keep, size_t(options_.top_k));
  auto by_logit = [](const std::pair<float, int32_t>& a, const std::pair<float, int32_t>& b) {
    return a.first > b.first || (a.first == b.first && a.second < b.second);
  };
  std::partial_sort(scratch_.begin(), scratch_.begin() + std::ptrdiff_t(keep), scratch_.end(),
                    by_logit);
  scratch_.resize(keep);
  // Softmax at the temperature over the kept candidates (max subtracted for range).
  const float top = scratch_.front().first;
  double total = 0;
  for (auto& [w, id] : scratch_) {
    w = float(std::exp(double(w - top) / double(options_.temperature)));
    total += w;
  }
  // Nucleus: the smallest prefix whose probability reaches top_p.
  if (options_.top_p < 1) {
    double mass = 0;
    size_t n = 0;
    while (n < scratch_.size()) {
      mass += scratch_[n++].first / total;
      if (mass >= double(options_.top_p)) break;
    }
    scratch_.resize(n);
    total = 0;
    for (const auto& c : scratch_) total += c.first;
  }
  const double u = std::uniform_real_distribution<double>(0.0, total)(rng_);
  double acc = 0;
  for (const auto& [w, id] : scratch_) {
    acc += w;
    if (u < acc) return id;
  }
  return scratch_.back().second;
}

}  // namespace occ::model
