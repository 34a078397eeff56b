#pragma once
// The real Quanser AERO (or AERO 2) through the Quanser HIL C API, loaded at run time.
//
// Lifecycle (backend.h), with what each state means on the rig:
//   configured  constructor: library loaded, board open, motors disabled at 0 V, LED amber
//   armed       start(): encoders zeroed (hil_set_encoder_counts), gyro bias measured at
//               rest over gyro_calibration_s (motors still off), then motors enabled at 0 V;
//               the read task is created (on the board's clock) but not started
//   running     the first write() starts the board's clock (hil_task_start at 1/period);
//               read() then blocks until the board's next sample, so the board paces the
//               loop; LED green while valid commands come
//   safe        safe(): 0 V, motors disabled, read task stopped, LED amber (red after a
//               fault); idempotent; the destructor does it too, then hil_close
//   (fault)     a failed HIL call: motors off first, LED red, then HilError is thrown
//
// Safety that does not rely on the rest of the system (motor_safety.h):
//   - every command is clamped to ±voltage_limit_v; a non-finite one gives 0 V;
//   - the pitch soft limit cuts any voltage that pushes further out near the ±60° stops;
//   - watchdog: 0 V when `watchdog_periods` reads pass without a valid write, or when that
//     much wall time passes without one (a thread: a stalled plant loop or a lockstep wait
//     for a dead controller); the next valid write resumes;
//   - hold limit (real time, set_hold_limit): the plant may hold the last applied command
//     while nobody answers (hold()), and a stalled plant leaves it on the board's outputs;
//     either way it is 0 V once the last fresh command is older than the hold limit: held
//     periods are counted, and the watchdog thread's time is the shorter of the two;
//   - the voltages really applied are reported in SensorReading::applied.
//
// Sensors (thesis sec. 4, 6.1): encoders → angles relative to the start position; gyro
// body rates with the start-up bias removed; yaw rate from gyro x, z and the pitch angle by
// yaw_rate_from_gyro_rad_s (estimation/sensor_reading.h), as the estimators do.
#include <Eigen/Core>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "../backend.h"
#include "hil_config.h"
#include "hil_library.h"
#include "motor_safety.h"

namespace aero::hil {

class HilBackend final : public plant::PlantBackend {
 public:
  enum class Mode { kConfigured, kArmed, kRunning, kSafe, kFault };

  // Opens the board. Throws HilError (library, symbol, board) or std::invalid_argument.
  HilBackend(HilSettings settings, double period_s);
  ~HilBackend() override;

  void start() override;
  SensorReading read(std::uint64_t k, std::int64_t t_ns) override;
  void write(const InputVector& u_v) override;
  void hold(const InputVector& u_v) override;
  void set_hold_limit(double hold_limit_s) override;
  loop::AutoReturn auto_return() const override;
  void safe() override;
  std::string name() const override;

  Mode mode() const { return mode_.load(); }
  // The board paces the loop (read() returns at the board's next sample).
  bool paces_loop() const { return true; }
  bool uses_read_task() const { return task_ != nullptr; }
  const Eigen::Vector3d& gyro_bias_rad_s() const { return gyro_bias_rad_s_; }
  // Raw channels of the last read that SensorReading has no field for.
  Eigen::Vector2d motor_currents_a() const { return currents_a_; }
  Eigen::Vector3d accelerometer_g() const { return accel_g_; }
  Eigen::Vector2d motor_tach_counts_s() const { return tach_counts_s_; }
  std::uint32_t watchdog_trips() const { return watchdog_trips_.load(); }
  std::uint32_t hold_limit_trips() const { return hold_trips_; }
  std::uint64_t soft_limited_writes() const { return soft_limited_; }
  std::uint64_t rejected_writes() const { return rejected_; }

 private:
  enum class Led { kGreen, kAmber, kRed };
  // One sample of every input channel, in the order of the channel lists below.
  struct Raw {
    double analog[2];
    t_int32 encoder[2];
    double other[8];
  };

  void check(t_error result, const std::string& call, const std::string& what_to_check);
  [[noreturn]] void fault(const std::string& what);
  Raw read_polled();
  Raw read_task();
  void start_clock();
  void calibrate_gyro();
  SensorReading convert(const Raw& raw, std::uint64_t k, std::int64_t t_ns);
  // Writes board voltages (project frame in, motor signs applied) and enables; io_ held.
  t_error output_locked(const InputVector& u_v, bool enable);
  void led_locked(Led led);
  // write() and hold(): a fresh command resets the watchdog and the hold count, a held one not.
  void apply(const InputVector& u_v, bool fresh);
  void watchdog_loop();
  void stop_watchdog();

  HilSettings s_;
  double period_s_;
  MotorLimits limits_;
  HilLibrary lib_;
  t_card card_ = nullptr;
  t_task task_ = nullptr;
  bool task_running_ = false;
  std::atomic<Mode> mode_{Mode::kConfigured};

  std::vector<t_uint32> analog_in_, encoders_, other_in_;

  // Outputs, shared with the watchdog thread.
  std::mutex io_;
  InputVector applied_v_ = InputVector::Zero();
  bool enabled_ = false;
  Led led_ = Led::kRed;
  bool led_known_ = false;

  // Watchdog.
  std::atomic<std::uint32_t> reads_without_write_{0};
  std::atomic<std::uint32_t> watchdog_trips_{0};
  std::chrono::steady_clock::time_point last_valid_write_;
  std::thread watchdog_;
  std::condition_variable watchdog_cv_;
  bool watchdog_stop_ = false;

  // Clock of the polled mode: the time of the first write, and reads since then.
  std::chrono::steady_clock::time_point clock_start_;
  std::uint64_t clocked_reads_ = 0;
  bool clock_started_ = false;

  Eigen::Vector3d gyro_bias_rad_s_ = Eigen::Vector3d::Zero();
  double pitch_rad_ = 0.0;
  double pitch_rate_rad_s_ = 0.0;
  Eigen::Vector2d currents_a_ = Eigen::Vector2d::Zero();
  Eigen::Vector3d accel_g_ = Eigen::Vector3d::Zero();
  Eigen::Vector2d tach_counts_s_ = Eigen::Vector2d::Zero();
  std::uint64_t soft_limited_ = 0, rejected_ = 0;
  bool soft_limit_active_ = false;

  // Hold limit (real time; 0 periods and no wall-time bound until set_hold_limit).
  bool hold_limited_ = false;
  std::uint64_t hold_limit_periods_ = 0, held_ = 0;
  double hold_limit_s_ = 0.0;
  std::uint32_t hold_trips_ = 0;
};

// The backend for `aero_plant --backend hil --hil-config FILE`. Throws config::ConfigError
// for a bad file, HilError for the library or the board.
std::unique_ptr<plant::PlantBackend> make_hil_backend(const std::string& config_path,
                                                      double period_s);

}  // namespace aero::hil

namespace aero::plant {
using hil::make_hil_backend;
}  // namespace aero::plant
