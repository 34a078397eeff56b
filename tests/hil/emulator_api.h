#pragma once
// What the emulated AERO (libaero_hil_emulator.so) offers tests beyond the Quanser HIL C
// functions it exports: a snapshot of what the backend wrote and of the emulated truth, the
// project's plant and sensor configuration, and a state to put the rig in. Tests reach these
// with dlsym on the same library the backend dlopens (one instance in the process).
//
// Behaviour chosen by environment variables, read at each hil_open:
//   AERO_HIL_EMU_BOARD_TYPE=T      the board type that is "plugged in" (quanser_aero_usb)
//   AERO_HIL_EMU_FAIL_OPEN=1       no board answers (unplugged)
//   AERO_HIL_EMU_FAIL_READ_AFTER=N read calls after the N-th fail (device removed)
//   AERO_HIL_EMU_NO_TASK=1         hil_task_create_reader is not supported
//   AERO_HIL_EMU_REALTIME=0        task reads and polled reads do not wait for the wall clock:
//                                  the emulated time advances one sample per task sample and
//                                  AERO_HIL_EMU_POLL_PERIOD_S (0.002) per polled hil_read
//   AERO_HIL_EMU_STATE_FILE=PATH   after every write and at close, one line
//                                  "open=.. en0=.. en1=.. v0=.. v1=.. led=r,g,b closes=..
//                                  powered_at_close=.." (replaced atomically), for tests that
//                                  watch another process
#include <cstdint>

#include "aero/estimation/aero_sensors.h"
#include "aero/model/plant_params.h"

extern "C" {

struct AeroHilEmuSnapshot {
  int open;  // a card is open
  int opens, closes;
  double analog_out_v[2];       // the last board voltages written (before the board's clamp)
  int enable[2];                // motor enables
  double led[3];                // r, g, b
  double max_abs_analog_out_v;  // largest |V| written since hil_open
  int powered_at_close;         // at hil_close a motor was enabled or its voltage non-zero
  int encoder_sets;             // hil_set_encoder_counts calls since hil_open
  int task_created, task_running, task_deleted;
  double task_frequency_hz;
  int task_clock;
  std::uint32_t task_buffer_samples;
  std::uint64_t task_samples, polled_reads;
  std::uint64_t analog_writes, digital_writes, other_writes;
  double t_s;                 // emulated time
  double x[4];                // true state (θp, θy, θ̇p, θ̇y) at the last sample
  double gyro_bias_rad_s[3];  // true gyro bias at the last sample
  int pitch_counts_per_rev, yaw_counts_per_rev;
};

int aero_hil_emu_snapshot(AeroHilEmuSnapshot* out);
// The plant and sensors of the next hil_open (default: the thesis' model, noise-free gyro).
void aero_hil_emu_configure(const aero::PlantParams* plant,
                            const aero::AeroSensorConfig* sensors);
// Puts the rig in state x now (when open) or at the next hil_open.
void aero_hil_emu_set_state(const double x[4]);
}

using AeroHilEmuSnapshotFn = int (*)(AeroHilEmuSnapshot*);
using AeroHilEmuConfigureFn = void (*)(const aero::PlantParams*, const aero::AeroSensorConfig*);
using AeroHilEmuSetStateFn = void (*)(const double*);
