#include "hil_config.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <stdexcept>
#include <string>

#include "aero/config/text_proto.h"
#include "aero/model/types.h"

namespace aero::hil {
namespace {

const std::string kDir = std::string(AERO_CONFIG_DIR) + "/hil/";

TEST(HilConfig, AeroFileHasTheAeroChannelMapAndResolutions) {
  const HilSettings s = load_hil_config(kDir + "aero.pbtxt");
  EXPECT_EQ(s.board_type, "quanser_aero_usb");
  EXPECT_EQ(s.board_id, "0");
  EXPECT_EQ(s.channels.motor_analog_out, (std::array<t_uint32, 2>{0, 1}));
  EXPECT_EQ(s.channels.motor_enable_digital_out, (std::array<t_uint32, 2>{0, 1}));
  EXPECT_EQ(s.channels.pitch_encoder, 2u);
  EXPECT_EQ(s.channels.yaw_encoder, 3u);
  EXPECT_EQ(s.channels.gyro_other, (std::array<t_uint32, 3>{3000, 3001, 3002}));
  EXPECT_EQ(s.channels.accel_other, (std::array<t_uint32, 3>{4000, 4001, 4002}));
  EXPECT_EQ(s.channels.tach_other, (std::array<t_uint32, 2>{14000, 14001}));
  EXPECT_EQ(s.channels.led_other_out, (std::array<t_uint32, 3>{11000, 11001, 11002}));
  EXPECT_EQ(s.pitch_counts_per_rev, 2048u);
  EXPECT_EQ(s.yaw_counts_per_rev, 4096u);
  EXPECT_DOUBLE_EQ(s.voltage_limit_v, 24.0);
  EXPECT_NEAR(s.pitch_soft_limit_rad, 50.0 * kPi / 180.0, 1e-12);
}

TEST(HilConfig, Aero2FileDiffersInPitchResolutionAndVoltage) {
  const HilSettings s = load_hil_config(kDir + "aero2.pbtxt");
  EXPECT_EQ(s.board_type, "quanser_aero2_usb");
  EXPECT_EQ(s.pitch_counts_per_rev, 2880u);
  EXPECT_EQ(s.yaw_counts_per_rev, 4096u);
  EXPECT_DOUBLE_EQ(s.voltage_limit_v, 15.0);
}

std::string write_temp(const std::string& text) {
  char name[] = "/tmp/aero_hil_config_XXXXXX";
  const int fd = mkstemp(name);
  EXPECT_GE(fd, 0);
  close(fd);
  std::ofstream(name) << text;
  return name;
}

void expect_config_error(const std::string& text, const std::string& needle) {
  const std::string path = write_temp(text);
  try {
    load_hil_config(path);
    ADD_FAILURE() << "no error for: " << text;
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(path + ":"), std::string::npos) << e.what();
  }
  std::remove(path.c_str());
}

TEST(HilConfig, BadValuesNameFileLineAndField) {
  expect_config_error("name: \"x\"\nboard_type: \"quanser_aero\"\n", "board_type");
  expect_config_error("name: \"x\"\nvoltage_limit_v: 30\n", "voltage_limit_v");
  // The AERO 2's range is lower: 24 V is refused there.
  expect_config_error("board_type: \"quanser_aero2_usb\"\nvoltage_limit_v: 24\n",
                      "voltage_limit_v");
  expect_config_error("pitch_soft_limit_deg: 65\n", "pitch_soft_limit_deg");
  expect_config_error("watchdog_periods: 0\n", "watchdog_periods");
  expect_config_error("signs { pitch_encoder: 2 }\n", "signs");
  expect_config_error("no_such_field: 1\n", "no_such_field");
}

TEST(HilConfig, AutoReturnIsOffUnlessTheFileTurnsItOnInsideItsEnvelope) {
  EXPECT_FALSE(load_hil_config(kDir + "aero.pbtxt").auto_return);
  EXPECT_FALSE(load_hil_config(kDir + "aero2.pbtxt").auto_return);
  const std::string path =
      write_temp("auto_return { enabled: true max_abs_pitch_deg: 5 max_abs_rate_deg_s: 8 }\n");
  const HilSettings s = load_hil_config(path);
  std::remove(path.c_str());
  EXPECT_TRUE(s.auto_return);
  EXPECT_NEAR(s.auto_return_max_pitch_rad, deg_to_rad(5.0), 1e-12);
  EXPECT_NEAR(s.auto_return_max_rate_rad_s, deg_to_rad(8.0), 1e-12);
  expect_config_error("auto_return { enabled: true max_abs_pitch_deg: 55 }\n",
                      "auto_return.max_abs_pitch_deg");
  expect_config_error("auto_return { max_abs_rate_deg_s: 0 }\n", "auto_return.max_abs_rate_deg_s");
}

TEST(HilConfig, LowerVoltageLimitIsAllowed) {
  const std::string path = write_temp("voltage_limit_v: 6.5\n");
  EXPECT_DOUBLE_EQ(load_hil_config(path).voltage_limit_v, 6.5);
  std::remove(path.c_str());
}

}  // namespace
}  // namespace aero::hil
