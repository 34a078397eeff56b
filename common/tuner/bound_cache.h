#pragma once
// Bounds kept on disk by exactly what they depend on, so the table and the tuner do not
// optimise the same case again (a nonlinear one takes a minute): the plant's and the
// scenario's text, the options, the method's version and the anchor's commands (the bound is
// a function of these alone). A bound is only ever read back for the inputs it came from.
#include <functional>
#include <string>
#include <vector>

#include "aero/tuner/tune.h"

namespace aero::tuner {

// Changed whenever the bound's method changes what it computes.
inline constexpr const char* kBoundMethodVersion = "anchored-sqp-2";

// $AERO_CACHE_DIR/bounds, else $HOME/.cache/aero/bounds, else "" (no cache).
std::string default_bound_cache();

// anchored_bound (cases.h) read from `dir` when it is there, written to it when computed;
// `dir` "" keeps nothing. The segments are not kept: a bound read back has none.
PerformanceBound cached_anchored_bound(const LoadedCase& c, const std::vector<NamedRun>& runs,
                                       const BoundOptions& options, const std::string& dir,
                                       bool* from_cache = nullptr);

// Each case's bound, anchored on the best run of `anchors` on it (run as the setup says).
void bound_cases(std::vector<TuneCase>& cases, const std::vector<LoadedController>& anchors,
                 const RunSetup& setup, const BoundOptions& options, const std::string& dir,
                 const std::function<void(const std::string&)>& say = {});

}  // namespace aero::tuner
