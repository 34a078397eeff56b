#pragma once
// The plant's options for real time beyond its period and deadline: the hold limit and the way
// back from the safe output (loop/arbiter.h, "Real time"). Kept apart from main.cc, which loads
// the plant model.
#include <string>

#include "aero/service/args.h"
#include "plant_node.h"

namespace aero::plant {

// Reads --hold-limit, --no-auto-return and --auto-return-periods into cfg (its timing already
// set); empty, or why they are nonsense (exit 2).
std::string read_realtime_options(const service::Args& args, PlantNodeConfig& cfg);

}  // namespace aero::plant
