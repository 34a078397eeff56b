#pragma once
// The one model run over a measured record: free runs driven by the logged voltages, from rest
// or from the state measured at a sample, and the measured state itself.
#include <vector>

#include "aero/model/plant_model.h"
#include "aero/sysid/record.h"

namespace aero::sysid {

// The model's input at sample i of a record: V(i − δ), 0 V before the record.
double delayed_input(const Record& r, int motor, std::size_t i, int delay_periods);
InputVector delayed_inputs(const Record& r, const PlantModel& model, std::size_t i);

// RK4 steps of at most 2 ms per period (what identification integrates with).
int substeps_for(double period_s);

// The model of p for a record: its locked joints held.
PlantModel record_model(const PlantParams& p, const Record& r);

struct Trajectory {
  std::vector<double> pitch, yaw, rotor[2];  // at each sample kept of [start, end)
};

// The rest state at sample 0: the first readings, zero rates and rotor speeds.
ModelState rest_state(const Record& r);
// Free run from rest at sample 0, every state kept (index i: the state at sample i).
std::vector<ModelState> own_states(const PlantModel& model, const Record& r, std::size_t end);
// Free run over [start, end) from x0 at start, every sample kept.
Trajectory simulate(const PlantModel& model, const Record& r, std::size_t start, std::size_t end,
                    const ModelState& x0);
// The same sampled at start, start + stride, ... < end; *x_end (if given) the state at end.
// Where both delayed inputs stay constant (an open-loop record's steps), one RK4 step spans up
// to max_step_s (whole periods, cut at every sample kept and input change); max_step_s <= 2 ms
// gives the steps of simulate().
Trajectory simulate_sampled(const PlantModel& model, const Record& r, std::size_t start,
                            std::size_t end, const ModelState& x0, std::size_t stride,
                            double max_step_s, ModelState* x_end = nullptr);
// The state at sample i as measured where it is logged (angles, their rates from a cubic
// Savitzky-Golay fit over ±0.1 s, rotor speeds) and `own` elsewhere.
ModelState measured_state(const Record& r, std::size_t i, const ModelState& own);

// Whether axis a of r is logged and moves (a locked joint's readings are not compared).
bool logged(const Record& r, int axis);

}  // namespace aero::sysid
