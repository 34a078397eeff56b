#include "hil_backend.h"

#include <spdlog/spdlog.h>

#include <cmath>
#include <stdexcept>

namespace aero::hil {
namespace {

using Clock = std::chrono::steady_clock;

constexpr double kTwoPi = 2.0 * kPi;
constexpr int kEncoderStillCounts = 2;  // calibration: the rig counts as still within this

HilSettings validated(HilSettings s, double period_s) {
  s.validate();
  if (!std::isfinite(period_s) || period_s < 1e-4 || period_s > 0.1) {
    throw std::invalid_argument("HIL backend: period_s must be in [1e-4, 0.1] s");
  }
  return s;
}

Clock::duration seconds(double s) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

}  // namespace

HilBackend::HilBackend(HilSettings settings, double period_s)
    : s_(validated(std::move(settings), period_s)),
      period_s_(period_s),
      limits_{s_.voltage_limit_v, s_.pitch_soft_limit_rad, s_.soft_limit_lookahead_s},
      lib_(s_.library, s_.error_library) {
  const auto& c = s_.channels;
  analog_in_ = {c.current_analog_in[0], c.current_analog_in[1]};
  encoders_ = {c.pitch_encoder, c.yaw_encoder};
  other_in_ = {c.gyro_other[0],  c.gyro_other[1],  c.gyro_other[2], c.accel_other[0],
               c.accel_other[1], c.accel_other[2], c.tach_other[0], c.tach_other[1]};
  if (!lib_.has_error_messages()) {
    spdlog::warn("HIL: msg_get_error_message not found in '{}' nor '{}': errors by number only",
                 s_.library, s_.error_library);
  }
  const t_error r = lib_.hil_open(s_.board_type.c_str(), s_.board_id.c_str(), &card_);
  if (r < 0 || card_ == nullptr) {
    card_ = nullptr;
    throw HilError("hil_open(\"" + s_.board_type + "\", \"" + s_.board_id +
                   "\") failed: " + lib_.error_message(r) +
                   ". Check: the AERO is connected by USB and switched on; board_type in " +
                   s_.source +
                   " matches the rig (quanser_aero_usb: AERO, quanser_aero2_usb: AERO 2); "
                   "board_id (\"0\": the first board); no other program (a QUARC model, "
                   "Quanser Interactive Labs, another aero_plant) has the board open");
  }
  // Whatever a previous run left on the board: motors off before anything else.
  std::lock_guard<std::mutex> lock(io_);
  const t_error off = output_locked(InputVector::Zero(), false);
  if (off < 0) {
    const std::string why = lib_.error_message(off);
    lib_.hil_close(card_);
    card_ = nullptr;
    throw HilError("HIL: cannot switch the motors off after hil_open: " + why +
                   ". Check the channels.motor*_analog_out/enable_digital_out of " + s_.source +
                   "; switch the AERO off at its power switch");
  }
  led_locked(Led::kAmber);
}

HilBackend::~HilBackend() {
  try {
    safe();
  } catch (...) {
    // Nothing may escape a destructor; safe() already tried the motors and logged.
  }
  stop_watchdog();
  if (task_ != nullptr) lib_.hil_task_delete(task_);
  if (card_ != nullptr) lib_.hil_close(card_);
}

std::string HilBackend::name() const { return "hil:" + s_.board_type + ":" + s_.board_id; }

void HilBackend::check(t_error result, const std::string& call, const std::string& what_to_check) {
  if (result >= 0) return;
  fault(call + " failed: " + lib_.error_message(result) + ". Check: " + what_to_check);
}

void HilBackend::fault(const std::string& what) {
  stop_watchdog();
  mode_ = Mode::kFault;
  const bool off = [&] {
    std::lock_guard<std::mutex> lock(io_);
    const bool ok = output_locked(InputVector::Zero(), false) >= 0;
    led_locked(Led::kRed);
    return ok;
  }();
  if (task_running_) {
    lib_.hil_task_stop(task_);
    task_running_ = false;
  }
  throw HilError("HIL " + name() + ": " + what +
                 (off ? ". Motors switched off."
                      : ". SWITCHING THE MOTORS OFF FAILED: switch the AERO off at its power "
                        "switch."));
}

void HilBackend::start() {
  if (mode_ != Mode::kConfigured) throw std::logic_error("HilBackend::start() called twice");
  const t_int32 zeros[2] = {0, 0};
  check(lib_.hil_set_encoder_counts(card_, encoders_.data(), 2, zeros), "hil_set_encoder_counts",
        "channels.pitch_encoder/yaw_encoder in " + s_.source);
  calibrate_gyro();
  if (s_.use_read_task) {
    const t_error r = lib_.hil_task_create_reader(
        card_, s_.task_buffer_samples, analog_in_.data(), 2, encoders_.data(), 2, nullptr, 0,
        other_in_.data(), static_cast<t_uint32>(other_in_.size()), &task_);
    if (r < 0) {
      task_ = nullptr;
      spdlog::warn(
          "HIL: no read task on the board's clock ({}): polled hil_read, paced by the "
          "process",
          lib_.error_message(r));
    }
  }
  t_error r;
  {
    std::lock_guard<std::mutex> lock(io_);
    r = output_locked(InputVector::Zero(), true);
  }
  check(r, "enabling the motors at 0 V (hil_write_digital, hil_write_analog)",
        "channels.motor*_enable_digital_out and motor*_analog_out in " + s_.source);
  last_valid_write_ = Clock::now();
  mode_ = Mode::kArmed;
  watchdog_stop_ = false;
  watchdog_ = std::thread(&HilBackend::watchdog_loop, this);
  spdlog::info(
      "HIL {}: armed, motors enabled at 0 V, {} reads, gyro bias ({:.4f}, {:.4f}, {:.4f}) "
      "rad/s",
      name(), task_ ? "board-clocked" : "polled", gyro_bias_rad_s_.x(), gyro_bias_rad_s_.y(),
      gyro_bias_rad_s_.z());
}

// Sec. 6.1: the gyro signals are calibrated before use. The bias is the mean of the rates at
// rest, motors off; the encoders must not move meanwhile (a moving rig biases the mean).
void HilBackend::calibrate_gyro() {
  const long n = std::lround(s_.gyro_calibration_s / period_s_);
  if (n <= 0) {
    spdlog::warn("HIL: gyro calibration off (gyro_calibration_s = 0): raw gyro rates");
    return;
  }
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int moved_counts = 0;
  auto next = Clock::now();
  for (long i = 0; i < n; ++i) {
    next += seconds(period_s_);
    std::this_thread::sleep_until(next);
    const Raw raw = read_polled();
    for (int j = 0; j < 3; ++j) sum[j] += s_.gyro_sign[j] * raw.other[j];
    moved_counts = std::max({moved_counts, std::abs(raw.encoder[0]), std::abs(raw.encoder[1])});
  }
  const Eigen::Vector3d mean = sum / static_cast<double>(n);
  if (moved_counts > kEncoderStillCounts) {
    fault("the AERO moved during the gyro calibration (an encoder moved by " +
          std::to_string(moved_counts) +
          " counts): let it hang still, motors off, and start again");
  }
  if (!mean.allFinite() || mean.cwiseAbs().maxCoeff() > s_.gyro_calibration_max_rad_s) {
    fault("gyro calibration: mean rate at rest (" + std::to_string(mean.x()) + ", " +
          std::to_string(mean.y()) + ", " + std::to_string(mean.z()) +
          ") rad/s exceeds gyro_calibration_max_rad_s = " +
          std::to_string(s_.gyro_calibration_max_rad_s) +
          ": the rig moved or the gyro is faulty; check channels.gyro_*_other");
  }
  gyro_bias_rad_s_ = mean;
}

HilBackend::Raw HilBackend::read_polled() {
  Raw raw{};
  check(lib_.hil_read(card_, analog_in_.data(), 2, encoders_.data(), 2, nullptr, 0,
                      other_in_.data(), static_cast<t_uint32>(other_in_.size()), raw.analog,
                      raw.encoder, nullptr, raw.other),
        "hil_read", "the USB cable and the AERO's power; the channels in " + s_.source);
  return raw;
}

HilBackend::Raw HilBackend::read_task() {
  Raw raw{};
  const t_int n = lib_.hil_task_read(task_, 1, raw.analog, raw.encoder, nullptr, raw.other);
  if (n < 0) {
    check(n, "hil_task_read",
          "the USB cable and the AERO's power; or the loop fell more than task_buffer_samples "
          "(" +
              std::to_string(s_.task_buffer_samples) + ") periods behind the board's clock");
  }
  return raw;
}

void HilBackend::start_clock() {
  clock_started_ = true;
  clock_start_ = Clock::now();
  clocked_reads_ = 0;
  if (task_ == nullptr) return;
  const t_error r = lib_.hil_task_start(task_, s_.task_clock, 1.0 / period_s_, kInfiniteSamples);
  if (r < 0) {
    spdlog::warn("HIL: hil_task_start at {} Hz on clock {} failed ({}): polled hil_read",
                 1.0 / period_s_, s_.task_clock, lib_.error_message(r));
    lib_.hil_task_delete(task_);
    task_ = nullptr;
    return;
  }
  task_running_ = true;
}

SensorReading HilBackend::read(std::uint64_t k, std::int64_t t_ns) {
  if (mode_ == Mode::kFault) throw HilError("HIL " + name() + ": read after a fault");
  Raw raw;
  if (task_running_) {
    raw = read_task();
  } else {
    if (clock_started_ && mode_ == Mode::kRunning) {
      // Polled: the process keeps the board's period; falling far behind is a fault, as the
      // read task's buffer overflow is.
      const auto due = clock_start_ + seconds(period_s_ * static_cast<double>(++clocked_reads_));
      const auto late = Clock::now() - due;
      if (late > seconds(period_s_ * s_.task_buffer_samples)) {
        fault("the loop fell " +
              std::to_string(std::chrono::duration<double>(late).count() / period_s_) +
              " periods behind the clock (more than task_buffer_samples)");
      }
      std::this_thread::sleep_until(due);
    }
    raw = read_polled();
  }
  // A period without a valid command: the watchdog counts it.
  if (mode_ == Mode::kRunning) {
    const std::uint32_t missed = reads_without_write_.fetch_add(1) + 1;
    if (missed > s_.watchdog_periods) {
      std::lock_guard<std::mutex> lock(io_);
      if (applied_v_ != InputVector::Zero()) {
        const t_error r = output_locked(InputVector::Zero(), enabled_);
        ++watchdog_trips_;
        led_locked(Led::kAmber);
        spdlog::warn("HIL watchdog: motors at 0 V after {} periods without a valid command",
                     s_.watchdog_periods);
        if (r < 0) spdlog::error("HIL watchdog: 0 V failed: {}", lib_.error_message(r));
      }
    }
  }
  return convert(raw, k, t_ns);
}

SensorReading HilBackend::convert(const Raw& raw, std::uint64_t k, std::int64_t t_ns) {
  SensorReading r;
  r.k = k;
  r.t_ns = t_ns;
  r.pitch_rad = s_.pitch_sign * raw.encoder[0] * kTwoPi / s_.pitch_counts_per_rev;
  r.yaw_rad = s_.yaw_sign * raw.encoder[1] * kTwoPi / s_.yaw_counts_per_rev;
  Eigen::Vector3d g;
  for (int j = 0; j < 3; ++j) g[j] = s_.gyro_sign[j] * raw.other[j] - gyro_bias_rad_s_[j];
  r.has_gyro = g.allFinite();
  r.gyro_rad_s = r.has_gyro ? g : Eigen::Vector3d::Zero();
  accel_g_ = {raw.other[3], raw.other[4], raw.other[5]};
  tach_counts_s_ = {raw.other[6], raw.other[7]};
  currents_a_ = {raw.analog[0], raw.analog[1]};
  pitch_rad_ = r.pitch_rad;
  pitch_rate_rad_s_ = r.has_gyro ? g.y() : std::nan("");  // θ̇p = gyro y (Fig. 8)
  std::lock_guard<std::mutex> lock(io_);
  r.applied = applied_v_;
  return r;
}

void HilBackend::write(const InputVector& u_v) { apply(u_v, true); }

// The plant holds the last applied command (no fresh one came): counted against the hold limit,
// and past it 0 V until a fresh command comes.
void HilBackend::hold(const InputVector& u_v) {
  if (!hold_limited_ || ++held_ <= hold_limit_periods_) {
    apply(u_v, false);
    return;
  }
  if (held_ == hold_limit_periods_ + 1) {
    ++hold_trips_;
    spdlog::warn("HIL: the last command held {} periods, the hold limit: motors at 0 V",
                 hold_limit_periods_);
  }
  apply(InputVector::Zero(), false);
}

void HilBackend::set_hold_limit(double hold_limit_s) {
  if (mode_ != Mode::kConfigured)
    throw std::logic_error("HilBackend::set_hold_limit() after start()");
  if (!std::isfinite(hold_limit_s) || hold_limit_s < 0.0) {
    throw std::invalid_argument("HIL backend: the hold limit must be finite and not negative");
  }
  hold_limited_ = true;
  hold_limit_s_ = hold_limit_s;
  hold_limit_periods_ = static_cast<std::uint64_t>(std::floor(hold_limit_s / period_s_ + 1e-9));
}

loop::AutoReturn HilBackend::auto_return() const {
  loop::AutoReturn r;
  r.enabled = s_.auto_return;
  r.envelope = loop::ReturnEnvelope{s_.auto_return_max_pitch_rad, s_.auto_return_max_rate_rad_s};
  return r;
}

void HilBackend::apply(const InputVector& u_v, bool fresh) {
  const Mode m = mode_;
  if (m == Mode::kSafe || m == Mode::kFault) return;  // off stays off
  if (m == Mode::kConfigured) throw std::logic_error("HilBackend::write() before start()");
  if (fresh) held_ = 0;
  const LimitedCommand c = limit_command(limits_, u_v, pitch_rad_, pitch_rate_rad_s_);
  if (c.rejected) ++rejected_;
  if (c.soft_limited) ++soft_limited_;
  if (c.soft_limited != soft_limit_active_) {
    soft_limit_active_ = c.soft_limited;
    if (c.soft_limited) {
      spdlog::warn("HIL: pitch soft limit: cutting the push beyond ±{:.0f}° (pitch {:.1f}°)",
                   rad_to_deg(s_.pitch_soft_limit_rad), rad_to_deg(pitch_rad_));
    }
  }
  t_error r;
  {
    std::lock_guard<std::mutex> lock(io_);
    r = output_locked(c.u_v, true);
    if (r >= 0) {
      if (!c.rejected && fresh) {
        reads_without_write_ = 0;
        last_valid_write_ = Clock::now();
      }
      led_locked(c.rejected || (!fresh && held_ > hold_limit_periods_) ? Led::kAmber : Led::kGreen);
    }
  }
  check(r, "hil_write_analog (motor voltages)", "the USB cable and the AERO's power");
  mode_ = Mode::kRunning;
  // The board's clock starts with the first command: the first board-clocked sample is one
  // period after it, however long the plant waited for that command.
  if (!clock_started_) start_clock();
}

t_error HilBackend::output_locked(const InputVector& u_v, bool enable) {
  const t_double board_v[2] = {s_.motor_sign[0] * u_v[kV0], s_.motor_sign[1] * u_v[kV1]};
  const t_boolean en[2] = {static_cast<t_boolean>(enable), static_cast<t_boolean>(enable)};
  const auto& c = s_.channels;
  // Disabling: 0 V first, then the enables; enabling: the enables, then the voltage.
  t_error r = 0;
  if (!enable) {
    r = lib_.hil_write_analog(card_, c.motor_analog_out.data(), 2, board_v);
    const t_error d = lib_.hil_write_digital(card_, c.motor_enable_digital_out.data(), 2, en);
    if (d >= 0) enabled_ = false;
    if (r >= 0) r = d;
  } else {
    if (!enabled_) {
      r = lib_.hil_write_digital(card_, c.motor_enable_digital_out.data(), 2, en);
      if (r < 0) return r;
      enabled_ = true;
    }
    r = lib_.hil_write_analog(card_, c.motor_analog_out.data(), 2, board_v);
  }
  if (r >= 0) applied_v_ = u_v;
  return r;
}

void HilBackend::led_locked(Led led) {
  if (!s_.led || (led_known_ && led == led_)) return;
  static constexpr t_double kColours[3][3] = {{0, 1, 0}, {1, 0.5, 0}, {1, 0, 0}};
  const t_error r = lib_.hil_write_other(card_, s_.channels.led_other_out.data(), 3,
                                         kColours[static_cast<int>(led)]);
  if (r < 0) {
    // The LED is information only: a failure must not stop the motors being handled.
    spdlog::warn("HIL: LED write failed: {}", lib_.error_message(r));
    return;
  }
  led_ = led;
  led_known_ = true;
}

void HilBackend::watchdog_loop() {
  // A stalled plant leaves the last command on the board: that too is a hold. At least two
  // periods, so that a hold limit of 0 (no holding) does not trip on a period's own jitter.
  auto timeout = seconds(period_s_ * s_.watchdog_periods);
  if (hold_limited_) timeout = std::min(timeout, seconds(std::max(hold_limit_s_, 2 * period_s_)));
  const auto tick = std::max(seconds(period_s_), timeout / 5);
  std::unique_lock<std::mutex> lock(io_);
  while (!watchdog_stop_) {
    watchdog_cv_.wait_for(lock, tick);
    if (watchdog_stop_ || mode_ != Mode::kRunning) continue;
    if (Clock::now() - last_valid_write_ > timeout && applied_v_ != InputVector::Zero()) {
      const t_error r = output_locked(InputVector::Zero(), enabled_);
      ++watchdog_trips_;
      led_locked(Led::kAmber);
      spdlog::warn("HIL watchdog: motors at 0 V, no valid command for {:.0f} ms",
                   std::chrono::duration<double, std::milli>(timeout).count());
      if (r < 0) spdlog::error("HIL watchdog: 0 V failed: {}", lib_.error_message(r));
    }
  }
}

void HilBackend::stop_watchdog() {
  {
    std::lock_guard<std::mutex> lock(io_);
    watchdog_stop_ = true;
  }
  watchdog_cv_.notify_all();
  if (watchdog_.joinable() && watchdog_.get_id() != std::this_thread::get_id()) watchdog_.join();
}

void HilBackend::safe() {
  if (card_ == nullptr) return;
  stop_watchdog();
  const Mode m = mode_;
  {
    std::lock_guard<std::mutex> lock(io_);
    const t_error r = output_locked(InputVector::Zero(), false);
    if (r < 0) {
      spdlog::error(
          "HIL {}: switching the motors off failed: {}; switch the AERO off at its "
          "power switch",
          name(), lib_.error_message(r));
    }
    led_locked(m == Mode::kFault ? Led::kRed : Led::kAmber);
  }
  if (task_running_) {
    lib_.hil_task_stop(task_);
    task_running_ = false;
  }
  if (m != Mode::kFault) mode_ = Mode::kSafe;
}

std::unique_ptr<plant::PlantBackend> make_hil_backend(const std::string& config_path,
                                                      double period_s) {
  return std::make_unique<HilBackend>(load_hil_config(config_path), period_s);
}

}  // namespace aero::hil
