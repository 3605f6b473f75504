// TokenSequence: the per-token structure that spatial attention and RoPE need (world_model.h).
#include <string>

#include "model/world_model.h"
#include "scenes/error.h"

namespace occ::model {

void TokenSequence::append(int32_t id) {
  ids.push_back(id);
  positions.push_back(next_position++);
  block.push_back(-1);
  query.push_back(0);
}

void TokenSequence::append(const std::vector<int32_t>& new_ids) {
  for (int32_t id : new_ids) append(id);
}

void TokenSequence::append_scene(const std::vector<int32_t>& new_ids) {
  if (new_ids.empty()) return;
  const int32_t b = next_block++;
  for (int32_t id : new_ids) {
    ids.push_back(id);
    positions.push_back(next_position++);
    block.push_back(b);
    query.push_back(0);
  }
}

void TokenSequence::append_queries(int32_t first_query_id, int count) {
  if (count <= 0) return;
  const int32_t b = next_block++;
  for (int i = 0; i < count; ++i) {
    ids.push_back(first_query_id + i);
    positions.push_back(next_position + i);  // the positions of the scene they predict
    block.push_back(b);
    query.push_back(1);
  }
}

void TokenSequence::validate(const WorldModelConfig& config, const std::string& where) const {
  const size_t n = ids.size();
  if (positions.size() != n || block.size() != n || query.size() != n)
    throw Error(where, "token sequence arrays differ in length (ids " + std::to_string(n) +
                           ", positions " + std::to_string(positions.size()) + ", block " +
                           std::to_string(block.size()) + ", query " +
                           std::to_string(query.size()) + ")");
  for (size_t i = 0; i < n; ++i) {
    const std::string at = "token " + std::to_string(i);
    if (ids[i] < 0 || ids[i] >= config.vocab_size)
      throw Error(where, at + " has id " + std::to_string(ids[i]) + " outside the vocabulary [0, " +
                             std::to_string(config.vocab_size) + ")");
    if (positions[i] < 0 || positions[i] >= config.max_positions)
      throw Error(where,
                  at + " has position " + std::to_string(positions[i]) +
                      " outside [0, max_positions = " + std::to_string(config.max_positions) + ")");
    if (block[i] < -1) throw Error(where, at + " has block " + std::to_string(block[i]));
    if (query[i] && block[i] < 0) throw Error(where, at + " is a query outside any block");
    // A block is one contiguous run, all queries or none: the mask and the KV cache rely on it.
    if (block[i] >= 0 && i > 0 && block[i - 1] != block[i]) {
      for (size_t j = 0; j < i; ++j)
        if (block[j] == block[i])
          throw Error(where, at + " continues block " + std::to_string(block[i]) +
                                 " after other tokens (blocks must be contiguous)");
    }
    if (block[i] >= 0 && i > 0 && block[i - 1] == block[i] && query[i] != query[i - 1])
      throw Error(where,
                  at + " mixes queries and scene tokens in block " + std::to_string(block[i]));
  }
}

}  // namespace occ::model
