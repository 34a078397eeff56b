#pragma once
// Bounds kept on disk by everything they depend on, so the table and the tuner do not
// optimise the same case again (a nonlinear one takes a minute): the plant's and scenario's
// text, the anchors' tunings, the sensors and estimator, the options, and the method's
// version. A bound is only ever read back for exactly the inputs it was computed from.
#include <functional>
#include <string>
#include <vector>

#include "aero/tuner/tune.h"

namespace aero::tuner {

// Bumped whenever the bound's method changes what it computes.
inline constexpr const char* kBoundMethodVersion = "anchored-sqp-1";

// $AERO_CACHE_DIR/bounds, else $HOME/.cache/aero/bounds, else "" (no cache).
std::string default_bound_cache();

// bound_cases (tune.h) with each case's bound read from `dir` when it is there and written
// to it when it was computed; `dir` "" keeps nothing.
void bound_cases_cached(std::vector<TuneCase>& cases, const std::vector<LoadedController>& anchors,
                        const RunSetup& setup, const BoundOptions& options, const std::string& dir,
                        const std::function<void(const std::string&)>& say = {});

}  // namespace aero::tuner
