#pragma once
// The HIL backend's settings: deploy/config/hil/*.pbtxt (schema common/config/hil.proto,
// aero.config.HilConfig), validated at load with file:line:field errors.
#include <array>
#include <cstdint>
#include <string>

#include "hil_api.h"

namespace aero::hil {

struct HilChannelMap {
  std::array<t_uint32, 2> motor_analog_out{0, 1};
  std::array<t_uint32, 2> motor_enable_digital_out{0, 1};
  t_uint32 pitch_encoder = 2;
  t_uint32 yaw_encoder = 3;
  std::array<t_uint32, 3> gyro_other{3000, 3001, 3002};
  std::array<t_uint32, 3> accel_other{4000, 4001, 4002};
  std::array<t_uint32, 2> tach_other{14000, 14001};
  std::array<t_uint32, 2> current_analog_in{0, 1};
  std::array<t_uint32, 3> led_other_out{11000, 11001, 11002};
};

struct HilSettings {
  std::string source;  // the file, for messages
  std::string library = "libhil.so";
  std::string error_library = "libquanser_common.so";
  std::string board_type = "quanser_aero_usb";
  std::string board_id = "0";
  HilChannelMap channels;
  int pitch_sign = 1, yaw_sign = 1;
  std::array<int, 3> gyro_sign{1, 1, 1};
  std::array<int, 2> motor_sign{1, 1};
  std::uint32_t pitch_counts_per_rev = 2048;
  std::uint32_t yaw_counts_per_rev = 4096;
  double voltage_limit_v = 24.0;
  std::uint32_t watchdog_periods = 25;
  double pitch_soft_limit_rad = 50.0 * 3.14159265358979323846 / 180.0;
  double soft_limit_lookahead_s = 0.05;
  double gyro_calibration_s = 2.0;
  double gyro_calibration_max_rad_s = 0.2;
  bool use_read_task = true;
  t_clock task_clock = kHardwareClock0;
  std::uint32_t task_buffer_samples = 50;
  bool led = true;
  // Real time, after the safe output (hil.proto HilAutoReturn): off unless the config says.
  bool auto_return = false;
  double auto_return_max_pitch_rad = 10.0 * 3.14159265358979323846 / 180.0;
  double auto_return_max_rate_rad_s = 15.0 * 3.14159265358979323846 / 180.0;

  // Throws std::invalid_argument naming the field when a value is out of range.
  void validate() const;
};

// The board types the backend knows, with their largest motor voltage [V].
double board_voltage_range_v(const std::string& board_type);  // 0: unknown board

// Throws config::ConfigError "file:line: field 'x' ..." on a bad file or value.
HilSettings load_hil_config(const std::string& path);

// Loads the settings' HIL library as the backend does (dlopen, every function it calls) and
// lets it go, opening no board: what a rig without the Quanser SDK is refused by before
// anything starts, --check included. Throws config::ConfigError naming the config's
// 'library' line.
void check_hil_library(const HilSettings& settings);

}  // namespace aero::hil
