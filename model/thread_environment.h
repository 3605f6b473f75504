// How libtorch's thread pool (OpenMP) and OpenBLAS's own share the cores. Both spin after their
// work by default (libgomp's active wait; OpenBLAS for 2^28 cycles), each stealing the cores the
// other pool needs next: on the 2-core VM that was ~20 % of a tokenizer training step and ~40 % of
// an encode (docs/PERFORMANCE.md). OMP_WAIT_POLICY=PASSIVE and OPENBLAS_THREAD_TIMEOUT=4 make
// idle threads sleep at once. No torch here: the `occ` launcher uses it before it loads libtorch.
#pragma once

namespace occ::model {

// Both libraries read these variables once, when they are loaded, and libgomp is loaded with
// `occ` itself (libavcodec -> libsoxr needs it). So: when OMP_WAIT_POLICY or
// OPENBLAS_THREAD_TIMEOUT is unset, sets it and re-executes this process with the same arguments
// (once: a marker variable stops a loop); values the user set are kept. Returns when the
// environment is in place, or when re-executing failed (the run is then only slower).
void ensure_thread_environment();

}  // namespace occ::model
