// jemalloc options compiled into the executable: keep freed pages mapped (retain, no decay) so
// that libtorch's large, short-lived tensors do not page-fault on every step.
extern "C" {
// Read by jemalloc at its initialisation; must be a global with exactly this name.
const char* malloc_conf = "retain:true,dirty_decay_ms:-1,muzzy_decay_ms:-1";
}
