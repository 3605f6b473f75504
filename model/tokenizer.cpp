#include "model/tokenizer.h"

#include <cstring>

#include "model/internal/tokenizer_net.h"
#include "scenes/error.h"

namespace occ::model {
namespace {

// Labels (B, X, Y, Z) uint8 -> B grids of `spec`.
std::vector<OccupancyGrid> grids_of(const torch::Tensor& labels_in, const GridSpec& spec) {
  const torch::Tensor labels = labels_in.contiguous();
  const size_t n = spec.count();
  std::vector<OccupancyGrid> out;
  for (int64_t b = 0; b < labels.size(0); ++b) {
    OccupancyGrid g = OccupancyGrid::empty(spec);
    std::memcpy(g.semantics.data(), labels.data_ptr<uint8_t>() + size_t(b) * n, n);
    out.push_back(std::move(g));
  }
  return out;
}

}  // namespace

struct SceneTokenizer::Impl {
  TokenizerNet net{nullptr};
  std::map<std::string, std::string> metadata;
  GridSpec spec;
  std::string where;
};

SceneTokenizer::SceneTokenizer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
SceneTokenizer::~SceneTokenizer() = default;
SceneTokenizer::SceneTokenizer(SceneTokenizer&&) noexcept = default;
SceneTokenizer& SceneTokenizer::operator=(SceneTokenizer&&) noexcept = default;

SceneTokenizer SceneTokenizer::load(const std::filesystem::path& weights) {
  configure_torch_threads();
  SafeTensors st = read_safetensors(weights);
  auto impl = std::make_unique<Impl>();
  impl->net = load_tokenizer_weights(st, weights.string());
  impl->net->eval();
  impl->metadata = st.metadata;
  impl->where = weights.string();
  const TokenizerConfig& c = impl->net->config;
  impl->spec = GridSpec::occ3d();
  impl->spec.nx = c.grid_x;
  impl->spec.ny = c.grid_y;
  impl->spec.nz = c.grid_z;
  return SceneTokenizer(std::move(impl));
}

const TokenizerConfig& SceneTokenizer::config() const { return impl_->net->config; }
void SceneTokenizer::set_decision_rule(const DecisionRule& rule) {
  TokenizerConfig c = impl_->net->config;
  c.occupied_margin = rule.occupied_margin;
  c.class_prior_correction = rule.class_prior_correction;
  c.validate(impl_->where + " (decision rule)");
  impl_->net->config = c;
}
const std::map<std::string, std::string>& SceneTokenizer::metadata() const { return impl_->metadata; }
int64_t SceneTokenizer::parameter_count() const { return impl_->net->parameter_count(); }

std::vector<TokenGrid> SceneTokenizer::encode(const std::vector<const OccupancyGrid*>& grids) const {
  if (grids.empty()) return {};
  torch::NoGradGuard no_grad;
  VoxelBatch batch = make_voxel_batch(grids, config());
  auto z = impl_->net->encoder(batch);
  auto idx = impl_->net->quantizer(z).indices.to(torch::kInt).contiguous();  // (B, h, w)
  std::vector<TokenGrid> out(grids.size());
  const int h = int(idx.size(1)), w = int(idx.size(2));
  for (size_t b = 0; b < grids.size(); ++b) {
    out[b].height = h;
    out[b].width = w;
    out[b].codes.resize(size_t(h) * size_t(w));
    std::memcpy(out[b].codes.data(), idx[int64_t(b)].data_ptr<int32_t>(), out[b].codes.size() * sizeof(int32_t));
  }
  return out;
}

TokenGrid SceneTokenizer::encode(const OccupancyGrid& grid) const { return encode({&grid}).front(); }

std::vector<OccupancyGrid> SceneTokenizer::decode(const std::vector<const TokenGrid*>& tokens) const {
  if (tokens.empty()) return {};
  const TokenizerConfig& c = config();
  const int h = c.tokens_x(), w = c.tokens_y();
  auto idx = torch::empty({int64_t(tokens.size()), h, w}, torch::kLong);
  int64_t* dst = idx.data_ptr<int64_t>();
  for (const TokenGrid* t : tokens) {
    if (t->height != h || t->width != w || t->codes.size() != size_t(h) * size_t(w))
      throw Error(impl_->where, "token grid of " + std::to_string(t->height) + " x " + std::to_string(t->width) +
                                    " does not match this tokenizer's " + std::to_string(h) + " x " + std::to_string(w));
    for (int32_t code : t->codes) {
      if (code < 0 || code >= c.codebook_size)
        throw Error(impl_->where, "token " + std::to_string(code) + " is outside the codebook [0, " +
                                      std::to_string(c.codebook_size) + ")");
      *dst++ = code;
    }
  }
  torch::NoGradGuard no_grad;
  return grids_of(decode_tokens(impl_->net, idx), impl_->spec);
}

OccupancyGrid SceneTokenizer::decode(const TokenGrid& tokens) const { return std::move(decode({&tokens}).front()); }

OccupancyGrid SceneTokenizer::reconstruct(const OccupancyGrid& grid) const {
  OccupancyGrid out = decode(encode(grid));
  out.spec = grid.spec;
  return out;
}

std::vector<OccupancyGrid> SceneTokenizer::reconstruct_under(const OccupancyGrid& grid,
                                                             const std::vector<DecisionRule>& rules) const {
  torch::NoGradGuard no_grad;
  const ForwardOut f = forward_net(impl_->net, make_voxel_batch({&grid}, config()));
  std::vector<OccupancyGrid> out;
  for (const torch::Tensor& labels : predict_labels_at(impl_->net, f.voxel_features, f.geo_logits, rules))
    out.push_back(std::move(grids_of(labels, grid.spec).front()));
  return out;
}

void SceneTokenizer::save(const std::filesystem::path& path, const std::map<std::string, std::string>& extra) const {
  std::map<std::string, std::string> meta = impl_->metadata;
  for (const auto& [k, v] : extra) meta[k] = v;  // format, version and config are rewritten
  write_safetensors(path, tokenizer_weights(impl_->net, DType::F16, meta));
}

std::vector<float> SceneTokenizer::codebook() const {
  auto cb = impl_->net->quantizer->codebook.detach().to(torch::kFloat).contiguous();
  return std::vector<float>(cb.data_ptr<float>(), cb.data_ptr<float>() + cb.numel());
}

}  // namespace occ::model
