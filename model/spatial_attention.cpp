// Spatial attention (model/internal/llama_net.h): the block/causal/query rule and a query-chunked
// attention whose backward recomputes each chunk (FlashAttention's recurrence without the tiling
// of keys), so no (Tq x Tk) matrix outlives one chunk. libtorch 1.13 has no fused kernel, and
// nn::MultiheadAttention's bool masks are wrong (MEASURED.md), hence our own.
#include <c10/core/impl/LocalDispatchKeySet.h>
#include <torch/autograd.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "model/internal/llama_net.h"
#include "scenes/error.h"

namespace occ::model {
namespace {

// Autocast must not reach inside: the passes choose their dtypes themselves (float32 scores and
// softmax), and backward runs without autocast anyway, so forward must not differ from it.
struct NoAutocast {
  c10::impl::ExcludeDispatchKeyGuard guard{c10::autocast_dispatch_keyset};
};

void check_inputs(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v,
                  const MaskInputs& m) {
  if (q.dim() != 4 || k.dim() != 4 || v.dim() != 4)
    throw Error("attention", "q, k and v must be (B, H, T, hd)");
  const int64_t B = q.size(0), H = q.size(1), Tq = q.size(2), Tk = k.size(2);
  if (k.size(0) != B || v.size(0) != B || k.size(1) != H || v.size(1) != H || v.size(2) != Tk ||
      k.size(3) != q.size(3))
    throw Error("attention", "q " + c10::str(q.sizes()) + ", k " + c10::str(k.sizes()) + ", v " +
                                 c10::str(v.sizes()) + " do not fit together");
  if (Tq > Tk) throw Error("attention", "more query rows than keys");
  if (m.row_block.sizes() != torch::IntArrayRef({B, Tq}) ||
      m.key_block.sizes() != torch::IntArrayRef({B, Tk}) ||
      m.key_query.sizes() != torch::IntArrayRef({B, Tk}))
    throw Error("attention", "mask inputs do not match (B, Tq) / (B, Tk)");
}

// One past the last key that any row in [r0, r1) may see: its own index (causal), or with
// spatial attention the end of its block. Computed on the host once per forward pass.
std::vector<int64_t> row_key_ends(const MaskInputs& m) {
  const torch::Tensor kb = m.key_block.to(torch::kCPU, torch::kLong).contiguous();
  const int64_t B = kb.size(0), Tk = kb.size(1), Tq = m.row_block.size(1), offset = Tk - Tq;
  std::vector<int64_t> ends(size_t(Tq), 0);
  const int64_t* p = kb.data_ptr<int64_t>();
  for (int64_t b = 0; b < B; ++b) {
    const int64_t* row = p + b * Tk;
    // Walk the keys backwards: the end of the block each key belongs to.
    int64_t block_end = Tk;
    for (int64_t j = Tk - 1; j >= offset; --j) {
      if (j + 1 < Tk && row[j + 1] != row[j]) block_end = j + 1;
      const int64_t self_end = j + 1;
      const int64_t end = (m.spatial && row[j] >= 0) ? std::max(self_end, block_end) : self_end;
      int64_t& e = ends[size_t(j - offset)];
      e = std::max(e, end);
    }
  }
  return ends;
}

// The allowed keys [0, key_end) of rows [r0, r1): (B, r1 - r0, key_end) bool.
torch::Tensor allowed_block(const MaskInputs& m, int64_t r0, int64_t r1, int64_t key_end) {
  const int64_t Tk = m.key_block.size(1), Tq = m.row_block.size(1), offset = Tk - Tq;
  const auto dev = m.key_block.device();
  const auto rows =
      torch::arange(offset + r0, offset + r1, torch::TensorOptions(torch::kLong).device(dev));
  const auto cols = torch::arange(0, key_end, torch::TensorOptions(torch::kLong).device(dev));
  const auto rb = m.row_block.narrow(1, r0, r1 - r0).unsqueeze(2);       // (B, r, 1)
  const auto kb = m.key_block.narrow(1, 0, key_end).unsqueeze(1);        // (B, 1, k)
  const auto kq = m.key_query.narrow(1, 0, key_end).unsqueeze(1);        // (B, 1, k)
  const auto same_block = (rb == kb) & (rb >= 0);                        // (B, r, k)
  auto visible = (cols.unsqueeze(0) <= rows.unsqueeze(1)).unsqueeze(0);  // (1, r, k) causal
  if (m.spatial) visible = visible | same_block;
  return visible & (kq.logical_not() | same_block);
}

// Scores and softmax in float32, or float64 for float64 inputs (the gradient tests).
torch::ScalarType score_dtype(const torch::Tensor& q) {
  return q.scalar_type() == torch::kDouble ? torch::kDouble : torch::kFloat;
}

// The chunk's softmax probabilities (B, H, r, k) in score_dtype with rows' log-sum-exp `lse` (B, H,
// r, 1) when given, else computed and returned through `lse_out`.
torch::Tensor chunk_probabilities(const torch::Tensor& qc, const torch::Tensor& kc,
                                  const torch::Tensor& allowed, double scale,
                                  const torch::Tensor* lse, torch::Tensor* lse_out) {
  auto s = torch::matmul(qc, kc.transpose(-2, -1)).to(score_dtype(qc));  // (B, H, r, k)
  s.mul_(scale);
  s.masked_fill_(allowed.unsqueeze(1).logical_not(), -std::numeric_limits<float>::infinity());
  if (lse) return s.sub_(*lse).exp_();
  auto m = s.logsumexp(-1, true);  // (B, H, r, 1); every row sees at least itself
  *lse_out = m;
  return s.sub_(m).exp_();
}

struct ChunkedAttention : public torch::autograd::Function<ChunkedAttention> {
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, torch::Tensor q,
                               torch::Tensor k, torch::Tensor v, torch::Tensor row_block,
                               torch::Tensor key_block, torch::Tensor key_query, bool spatial,
                               int64_t chunk) {
    NoAutocast no_autocast;
    const MaskInputs m{row_block, key_block, key_query, spatial};
    const int64_t Tq = q.size(2);
    const double scale = 1.0 / std::sqrt(double(q.size(3)));
    const std::vector<int64_t> ends = row_key_ends(m);
    auto out = torch::empty_like(q);
    auto lse = torch::empty({q.size(0), q.size(1), Tq, 1}, q.options().dtype(score_dtype(q)));
    for (int64_t r0 = 0; r0 < Tq; r0 += chunk) {
      const int64_t r1 = std::min(Tq, r0 + chunk);
      const int64_t ke = *std::max_element(ends.begin() + r0, ends.begin() + r1);
      const auto qc = q.narrow(2, r0, r1 - r0), kc = k.narrow(2, 0, ke), vc = v.narrow(2, 0, ke);
      torch::Tensor lse_c;
      const auto p =
          chunk_probabilities(qc, kc, allowed_block(m, r0, r1, ke), scale, nullptr, &lse_c);
      out.narrow(2, r0, r1 - r0).copy_(torch::matmul(p.to(v.scalar_type()), vc));
      lse.narrow(2, r0, r1 - r0).copy_(lse_c);
    }
    ctx->save_for_backward({q, k, v, out, lse, row_block, key_block, key_query});
    ctx->saved_data["spatial"] = spatial;
    ctx->saved_data["chunk"] = chunk;
    return out;
  }

  static torch::autograd::tensor_list backward(torch::autograd::AutogradContext* ctx,
                                               torch::autograd::tensor_list grads) {
    NoAutocast no_autocast;
    const auto saved = ctx->get_saved_variables();
    const auto &q = saved[0], &k = saved[1], &v = saved[2], &out = saved[3], &lse = saved[4];
    const MaskInputs m{saved[5], saved[6], saved[7], ctx->saved_data["spatial"].toBool()};
    const int64_t chunk = ctx->saved_data["chunk"].toInt();
    const int64_t Tq = q.size(2);
    const double scale = 1.0 / std::sqrt(double(q.size(3)));
    const auto acc = score_dtype(q);  // accumulation dtype
    const auto dout = grads[0].to(acc);
    const std::vector<int64_t> ends = row_key_ends(m);
    auto dq = torch::empty(q.sizes(), q.options().dtype(acc));
    auto dk = torch::zeros(k.sizes(), k.options().dtype(acc));
    auto dv = torch::zeros(v.sizes(), v.options().dtype(acc));
    // delta_i = sum_d dO_id O_id: the softmax Jacobian's row term, (B, H, Tq, 1).
    const auto delta = (dout * out.to(acc)).sum(-1, true);
    const auto mm_dtype = q.scalar_type();
    for (int64_t r0 = 0; r0 < Tq; r0 += chunk) {
      const int64_t r1 = std::min(Tq, r0 + chunk), n = r1 - r0;
      const int64_t ke = *std::max_element(ends.begin() + r0, ends.begin() + r1);
      const auto qc = q.narrow(2, r0, n), kc = k.narrow(2, 0, ke), vc = v.narrow(2, 0, ke);
      const auto lse_c = lse.narrow(2, r0, n);
      auto p = chunk_probabilities(qc, kc, allowed_block(m, r0, r1, ke), scale, &lse_c,
                                   nullptr);    // (B,H,n,ke)
      const auto do_c = dout.narrow(2, r0, n);  // (B,H,n,hd)
      dv.narrow(2, 0, ke).add_(
          torch::matmul(p.transpose(-2, -1).to(mm_dtype), do_c.to(mm_dtype)).to(acc));
      // dS = P * (dO V^T - delta) * scale, in place over P.
      auto ds = p.mul_(torch::matmul(do_c.to(mm_dtype), vc.transpose(-2, -1))
                           .to(acc)
                           .sub_(delta.narrow(2, r0, n)));
      ds.mul_(scale);
      const auto ds_mm = ds.to(mm_dtype);
      dq.narrow(2, r0, n).copy_(torch::matmul(ds_mm, kc));
      dk.narrow(2, 0, ke).add_(torch::matmul(ds_mm.transpose(-2, -1), qc).to(acc));
    }
    return {dq.to(q.scalar_type()), dk.to(k.scalar_type()), dv.to(v.scalar_type()),
            torch::Tensor(),        torch::Tensor(),        torch::Tensor(),
            torch::Tensor(),        torch::Tensor()};
  }
};

}  // namespace

torch::Tensor attention_allowed(const MaskInputs& mask, int64_t row_begin, int64_t row_end) {
  return allowed_block(mask, row_begin, row_end, mask.key_block.size(1));
}

torch::Tensor chunked_attention(const torch::Tensor& q, const torch::Tensor& k,
                                const torch::Tensor& v, const MaskInputs& mask, int64_t chunk) {
  check_inputs(q, k, v, mask);
  if (chunk <= 0) throw Error("attention", "chunk must be positive");
  return ChunkedAttention::apply(q, k, v, mask.row_block, mask.key_block, mask.key_query,
                                 mask.spatial, chunk);
}

torch::Tensor naive_attention(const torch::Tensor& q, const torch::Tensor& k,
                              const torch::Tensor& v, const MaskInputs& mask) {
  check_inputs(q, k, v, mask);
  auto s = torch::matmul(q, k.transpose(-2, -1)).to(score_dtype(q)) / std::sqrt(double(q.size(3)));
  const auto allowed = attention_allowed(mask, 0, q.size(2)).unsqueeze(1);  // (B, 1, Tq, Tk)
  s = s.masked_fill(allowed.logical_not(), -std::numeric_limits<float>::infinity());
  return torch::matmul(torch::softmax(s, -1).to(v.scalar_type()), v);
}

}  // namespace occ::model
