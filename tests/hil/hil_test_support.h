#pragma once
// Shared by the HIL tests: the emulated AERO opened with dlopen (the same instance the
// backend loads), configured with the project's plant and sensor files, and settings that
// point the backend at it.
#include <dlfcn.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <stdexcept>
#include <string>

#include "aero/config/plant_loader.h"
#include "aero/config/sensor_loader.h"
#include "emulator_api.h"
#include "hil_config.h"

namespace aero::hil::test {

class Emulator {
 public:
  explicit Emulator(const char* path = AERO_HIL_EMULATOR)
      : handle_(dlopen(path, RTLD_NOW | RTLD_LOCAL)) {
    if (handle_ == nullptr) throw std::runtime_error(dlerror());
    snapshot_ = reinterpret_cast<AeroHilEmuSnapshotFn>(dlsym(handle_, "aero_hil_emu_snapshot"));
    configure_ = reinterpret_cast<AeroHilEmuConfigureFn>(dlsym(handle_, "aero_hil_emu_configure"));
    set_state_ = reinterpret_cast<AeroHilEmuSetStateFn>(dlsym(handle_, "aero_hil_emu_set_state"));
    if (!snapshot_ || !configure_ || !set_state_) throw std::runtime_error("emulator API missing");
  }
  ~Emulator() { dlclose(handle_); }
  AeroHilEmuSnapshot snapshot() const {
    AeroHilEmuSnapshot s{};
    snapshot_(&s);
    return s;
  }
  void configure(const PlantParams& p, const AeroSensorConfig& s) const { configure_(&p, &s); }
  void set_state(const double x[4]) const { set_state_(x); }

 private:
  void* handle_;
  AeroHilEmuSnapshotFn snapshot_;
  AeroHilEmuConfigureFn configure_;
  AeroHilEmuSetStateFn set_state_;
};

inline const char* const kEmuVariables[] = {
    "AERO_HIL_EMU_BOARD_TYPE", "AERO_HIL_EMU_FAIL_OPEN", "AERO_HIL_EMU_FAIL_READ_AFTER",
    "AERO_HIL_EMU_NO_TASK",    "AERO_HIL_EMU_REALTIME",  "AERO_HIL_EMU_POLL_PERIOD_S",
    "AERO_HIL_EMU_STATE_FILE"};

// Each test: the project's nonlinear plant and AERO sensors; emulated time not tied to the
// wall clock unless a test asks (AERO_HIL_EMU_REALTIME=1).
class HilTest : public ::testing::Test {
 protected:
  void SetUp() override {
    for (const char* v : kEmuVariables) unsetenv(v);
    setenv("AERO_HIL_EMU_REALTIME", "0", 1);
    const std::string dir = AERO_CONFIG_DIR;
    plant_ = config::load_plant(dir + "/plant/nonlinear.pbtxt").params;
    sensors_ = config::load_sensors(dir + "/sensors/aero.pbtxt").config;
    emu().configure(plant_, sensors_);
  }
  static const Emulator& emu() {
    static const Emulator e;
    return e;
  }
  static HilSettings settings() {
    HilSettings s;
    s.source = "test settings";
    s.library = AERO_HIL_EMULATOR;
    s.error_library = "";
    s.gyro_calibration_s = 0.1;
    return s;
  }
  const AeroSensorConfig& sensors() const { return sensors_; }

  PlantParams plant_;
  AeroSensorConfig sensors_;
};

struct Rgb {
  double r, g, b;
};
inline constexpr Rgb kGreen{0, 1, 0}, kAmber{1, 0.5, 0}, kRed{1, 0, 0};

inline void expect_led(const AeroHilEmuSnapshot& s, const Rgb& c) {
  EXPECT_EQ(s.led[0], c.r);
  EXPECT_EQ(s.led[1], c.g);
  EXPECT_EQ(s.led[2], c.b);
}

}  // namespace aero::hil::test
