#include "hil_config.h"

#include <cmath>
#include <stdexcept>

#include "aero/config/hil.pb.h"
#include "aero/config/rules.h"
#include "aero/config/text_proto.h"
#include "aero/model/rig.h"
#include "aero/model/types.h"
#include "hil_library.h"

namespace aero::hil {
namespace {

void require(bool ok, const std::string& field, const std::string& what) {
  if (!ok) throw std::invalid_argument("HIL config: " + field + " " + what);
}

bool is_sign(int s) { return s == 1 || s == -1; }

}  // namespace

double board_voltage_range_v(const std::string& board_type) {
  // AERO: ±24 V motor amplifiers (thesis sec. 6.1). AERO 2: ±15 V, as Quanser's own AERO 2
  // examples clip the command.
  if (board_type == "quanser_aero_usb") return 24.0;
  if (board_type == "quanser_aero2_usb") return 15.0;
  return 0.0;
}

void HilSettings::validate() const {
  require(!library.empty(), "library", "is empty");
  const double range_v = board_voltage_range_v(board_type);
  require(range_v > 0.0, "board_type",
          "'" + board_type + "' is not one of quanser_aero_usb, quanser_aero2_usb");
  require(!board_id.empty(), "board_id", "is empty");
  require(std::isfinite(voltage_limit_v) && voltage_limit_v > 0.0 && voltage_limit_v <= range_v,
          "voltage_limit_v", "must be in (0, " + std::to_string(range_v) + "] V for " + board_type);
  require(pitch_counts_per_rev >= 16 && pitch_counts_per_rev <= (1u << 24), "pitch_counts_per_rev",
          "must be in [16, 2^24]");
  require(yaw_counts_per_rev >= 16 && yaw_counts_per_rev <= (1u << 24), "yaw_counts_per_rev",
          "must be in [16, 2^24]");
  require(watchdog_periods >= 1 && watchdog_periods <= 1000, "watchdog_periods",
          "must be in [1, 1000]");
  require(std::isfinite(pitch_soft_limit_rad) && pitch_soft_limit_rad > 0.0 &&
              pitch_soft_limit_rad < deg_to_rad(60.0),
          "pitch_soft_limit_deg", "must be in (0, 60) deg: the stops are at ±60°");
  require(std::isfinite(soft_limit_lookahead_s) && soft_limit_lookahead_s >= 0.0 &&
              soft_limit_lookahead_s <= 1.0,
          "soft_limit_lookahead_s", "must be in [0, 1] s");
  require(
      std::isfinite(gyro_calibration_s) && gyro_calibration_s >= 0.0 && gyro_calibration_s <= 60.0,
      "gyro_calibration_s", "must be in [0, 60] s");
  require(std::isfinite(gyro_calibration_max_rad_s) && gyro_calibration_max_rad_s > 0.0,
          "gyro_calibration_max_rad_s", "must be > 0");
  require(task_buffer_samples >= 2 && task_buffer_samples <= 10000, "task_buffer_samples",
          "must be in [2, 10000]");
  require(is_sign(pitch_sign) && is_sign(yaw_sign), "signs.pitch_encoder/yaw_encoder",
          "must be +1 or -1");
  require(is_sign(gyro_sign[0]) && is_sign(gyro_sign[1]) && is_sign(gyro_sign[2]),
          "signs.gyro_x/y/z", "must be +1 or -1");
  require(is_sign(motor_sign[0]) && is_sign(motor_sign[1]), "signs.motor0/motor1",
          "must be +1 or -1");
  require(std::isfinite(auto_return_max_pitch_rad) && auto_return_max_pitch_rad > 0.0 &&
              auto_return_max_pitch_rad < pitch_soft_limit_rad,
          "auto_return.max_abs_pitch_deg", "must be in (0, pitch_soft_limit_deg) deg");
  require(
      std::isfinite(auto_return_max_rate_rad_s) && auto_return_max_rate_rad_s > 0.0 &&
          auto_return_max_rate_rad_s <= rig::kMaxRate_rad_s,
      "auto_return.max_abs_rate_deg_s",
      "must be in (0, " + std::to_string(std::lround(rad_to_deg(rig::kMaxRate_rad_s))) + "] deg/s");
}

HilSettings load_hil_config(const std::string& path) {
  config::HilConfig p;
  const config::TextProtoFile file(path, &p);
  config::check_rules(file, p);
  HilSettings s;
  s.source = path;
  s.library = p.library();
  s.error_library = p.error_library();
  s.board_type = p.board_type();
  s.board_id = p.board_id();
  const config::HilChannels& c = p.channels();
  s.channels.motor_analog_out = {c.motor0_analog_out(), c.motor1_analog_out()};
  s.channels.motor_enable_digital_out = {c.motor0_enable_digital_out(),
                                         c.motor1_enable_digital_out()};
  s.channels.pitch_encoder = c.pitch_encoder();
  s.channels.yaw_encoder = c.yaw_encoder();
  s.channels.gyro_other = {c.gyro_x_other(), c.gyro_y_other(), c.gyro_z_other()};
  s.channels.accel_other = {c.accel_x_other(), c.accel_y_other(), c.accel_z_other()};
  s.channels.tach_other = {c.motor0_tach_other(), c.motor1_tach_other()};
  s.channels.current_analog_in = {c.motor0_current_analog_in(), c.motor1_current_analog_in()};
  s.channels.led_other_out = {c.led_red_other_out(), c.led_green_other_out(),
                              c.led_blue_other_out()};
  const config::HilSigns& g = p.signs();
  s.pitch_sign = g.pitch_encoder();
  s.yaw_sign = g.yaw_encoder();
  s.gyro_sign = {g.gyro_x(), g.gyro_y(), g.gyro_z()};
  s.motor_sign = {g.motor0(), g.motor1()};
  s.pitch_counts_per_rev = p.pitch_counts_per_rev();
  s.yaw_counts_per_rev = p.yaw_counts_per_rev();
  s.voltage_limit_v = p.voltage_limit_v();
  s.watchdog_periods = p.watchdog_periods();
  s.pitch_soft_limit_rad = deg_to_rad(p.pitch_soft_limit_deg());
  s.soft_limit_lookahead_s = p.soft_limit_lookahead_s();
  s.gyro_calibration_s = p.gyro_calibration_s();
  s.gyro_calibration_max_rad_s = p.gyro_calibration_max_rad_s();
  s.use_read_task = p.use_read_task();
  s.task_clock = p.task_clock();
  s.task_buffer_samples = p.task_buffer_samples();
  s.led = p.led();
  s.auto_return = p.auto_return().enabled();
  s.auto_return_max_pitch_rad = deg_to_rad(p.auto_return().max_abs_pitch_deg());
  s.auto_return_max_rate_rad_s = deg_to_rad(p.auto_return().max_abs_rate_deg_s());
  try {
    s.validate();
  } catch (const std::invalid_argument& e) {
    // "HIL config: <field> <what>" → the file's line of that field.
    std::string msg = e.what();
    const std::string prefix = "HIL config: ";
    msg = msg.substr(prefix.size());
    const std::string field = msg.substr(0, msg.find(' '));
    file.fail(field.substr(0, field.find('/')), msg.substr(msg.find(' ') + 1));
  }
  return s;
}

void check_hil_library(const HilSettings& settings) {
  try {
    const HilLibrary library(settings.library, settings.error_library);
  } catch (const HilError& e) {
    config::HilConfig p;
    const config::TextProtoFile file(settings.source, &p);
    file.fail("library", e.what());
  }
}

}  // namespace aero::hil
