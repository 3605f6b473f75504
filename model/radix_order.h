// Sorting orders of float keys by LSD radix sort: the Lovasz-softmax loss sorts every voxel's
// error once per class and step, and torch 1.13's CPU sort was a quarter of a training step.
#pragma once

#include <cstdint>

namespace occ::model {

// Writes to `order` the indices 0..n-1 arranged so that keys[order[i]] is non-increasing; equal
// keys keep their index order (stable). Keys must be non-negative or +0 (no NaN, no -0.0): the
// Lovasz errors |fg - p| always are. Returns false, leaving `order` unspecified, if a key is not.
bool descending_order(const float* keys, int64_t n, int64_t* order);

}  // namespace occ::model
