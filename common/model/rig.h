#pragma once
// What the Quanser AERO can physically do: the one place configs, the actuation gate and the
// offline tools' data checks take the rig's ranges from.
#include <cmath>

namespace aero::rig {

// The amplifier's output range; the plant's actuation gate clamps every command to it.
inline constexpr double kMotorVoltageLimit_v = 24.0;
// Mechanical pitch stops (thesis sec. 4: ±60°); the encoder can read a little past them.
inline constexpr double kPitchStop_rad = M_PI / 3.0;
inline constexpr double kPitchReadable_rad = 70.0 * M_PI / 180.0;
// Faster than any rate the rotors can produce (the free yaw spin-up peaks near 10 rad/s).
inline constexpr double kMaxRate_rad_s = 50.0;

}  // namespace aero::rig
