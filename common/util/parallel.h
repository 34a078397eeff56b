#pragma once
// Independent pieces of work over the cores: the tuner's candidates, the bound's anchors, the
// columns of a fit's finite-difference Jacobian. Each task writes only its own result, so the
// numbers are the same with any number of jobs.
#include <functional>

namespace aero::util {

// Runs task(i) for i in [0, n), `jobs` at a time (the calling thread is one of them); the
// first exception a task throws is rethrown once all have stopped.
void parallel_for(int n, int jobs, const std::function<void(int)>& task);

// The machine's cores, at least 1.
int cores();

}  // namespace aero::util
