// Progress lines of the whole-split commands (occ forecast, occ eval): one status line rewritten
// in place on a terminal; a line per 10 % otherwise (logs, CI).
#pragma once

#include "analysis/evaluate.h"

namespace occ::app {

// An empty function when `quiet`, so callers can pass it on unconditionally.
ProgressFn progress_printer(const char* verb, bool quiet);

}  // namespace occ::app
