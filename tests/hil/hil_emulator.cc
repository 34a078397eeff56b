// The emulated Quanser AERO: a shared library exporting the Quanser HIL C functions the
// backend uses (services/plant/hil/hil_api.h), behind which the project's PlantModel
// (RK4, 1 ms steps) and AeroSensors (gyro noise and bias) stand for the rig. Encoders are
// quantised to counts as the AERO's are (pitch 2048, yaw 4096 counts/rev; AERO 2 pitch
// 2880). Not modelled: the motors' electrical dynamics (currents are V / 8 Ω, tachometers
// 0, motor encoders 0) — enough to tell the channels apart, not a motor model.
// Options and the test interface: emulator_api.h.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <type_traits>

#include "aero/model/plant_model.h"
#include "emulator_api.h"
#include "hil_api.h"

#define AERO_EXPORT extern "C" __attribute__((visibility("default")))

using namespace aero::hil;
using Clock = std::chrono::steady_clock;

namespace {

enum EmuError : t_error {
  kNoBoard = -1001,
  kBadChannel = -1002,
  kDeviceRemoved = -1003,
  kNotSupported = -1004,
  kBufferOverflow = -1005,
  kInvalidArgument = -1006,
  kTaskState = -1007,
};

const char* message_of(t_error code) {
  switch (code) {
    case kNoBoard:
      return "The board could not be found (emulated AERO: not plugged in, or another board type).";
    case kBadChannel:
      return "An invalid channel number was given (emulated AERO).";
    case kDeviceRemoved:
      return "The device was removed (emulated AERO: injected read failure).";
    case kNotSupported:
      return "The operation is not supported by the board (emulated AERO).";
    case kBufferOverflow:
      return "The task buffer overflowed: samples were not read in time (emulated AERO).";
    case kInvalidArgument:
      return "An invalid argument was passed (emulated AERO).";
    case kTaskState:
      return "The task is not in a state for this operation (emulated AERO).";
    default:
      return nullptr;
  }
}

struct Options {
  std::string board_type = "quanser_aero_usb";
  bool fail_open = false;
  long fail_read_after = -1;
  bool no_task = false;
  bool realtime = true;
  double poll_period_s = 0.002;
  std::string state_file;

  static Options from_env() {
    Options o;
    auto env = [](const char* n) {
      const char* v = std::getenv(n);
      return v ? std::string(v) : std::string();
    };
    if (!env("AERO_HIL_EMU_BOARD_TYPE").empty()) o.board_type = env("AERO_HIL_EMU_BOARD_TYPE");
    o.fail_open = env("AERO_HIL_EMU_FAIL_OPEN") == "1";
    if (!env("AERO_HIL_EMU_FAIL_READ_AFTER").empty())
      o.fail_read_after = std::atol(env("AERO_HIL_EMU_FAIL_READ_AFTER").c_str());
    o.no_task = env("AERO_HIL_EMU_NO_TASK") == "1";
    o.realtime = env("AERO_HIL_EMU_REALTIME") != "0";
    if (!env("AERO_HIL_EMU_POLL_PERIOD_S").empty())
      o.poll_period_s = std::atof(env("AERO_HIL_EMU_POLL_PERIOD_S").c_str());
    o.state_file = env("AERO_HIL_EMU_STATE_FILE");
    return o;
  }
};

struct Board {
  std::mutex m;
  aero::PlantParams plant = aero::thesis_rigid_params();
  aero::AeroSensorConfig sensor_config;
  std::optional<aero::StateVector> pending_state;

  Options opt;
  bool open = false;
  std::unique_ptr<aero::PlantModel> model;
  aero::ModelState s = aero::ModelState::Zero();  // the body and the rotors
  std::unique_ptr<aero::AeroSensors> sensors;
  aero::StateVector x = aero::StateVector::Zero();
  double t_s = 0.0;
  std::uint64_t k = 0;
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();
  Clock::time_point opened_at;
  std::int64_t zero_raw[4] = {}, set_value[4] = {};
  long reads = 0;
  AeroHilEmuSnapshot snap{};

  // The read task.
  bool task_exists = false;
  double task_t0_s = 0.0;
  Clock::time_point task_started_at;
  t_uint32 task_n_analog = 0, task_n_encoder = 0, task_n_other = 0;
  t_uint32 task_analog[8], task_encoder[8], task_other[16];
};

Board& board() {
  static Board b;
  return b;
}
t_card card_handle() { return reinterpret_cast<t_card>(&board()); }
t_task task_handle() { return reinterpret_cast<t_task>(&board().task_exists); }

int counts_per_rev(const Board& b, int encoder) {
  if (encoder == 2) return b.opt.board_type == "quanser_aero2_usb" ? 2880 : 2048;
  if (encoder == 3) return 4096;
  return 2048;  // motor encoders (not modelled: they read 0)
}

std::int64_t raw_counts(const Board& b, int encoder) {
  if (encoder < 2) return 0;
  const double angle = encoder == 2 ? b.x[aero::kPitch] : b.x[aero::kYaw];
  return static_cast<std::int64_t>(
      std::floor(angle * counts_per_rev(b, encoder) / (2 * aero::kPi) + 0.5));
}

aero::InputVector motor_voltages(const Board& b) {
  aero::InputVector u;
  for (int i = 0; i < 2; ++i) {
    const double v = std::max(-24.0, std::min(24.0, b.snap.analog_out_v[i]));
    u[i] = b.snap.enable[i] ? v : 0.0;
  }
  return u;
}

// Integrates to t_target with the voltages in force, then samples the gyro.
void advance_to(Board& b, double t_target) {
  const aero::InputVector u = motor_voltages(b);
  while (b.t_s < t_target - 1e-12) {
    const double dt = std::min(0.001, t_target - b.t_s);
    b.model->integrate(b.s, u, dt, 1);
    b.x = b.s.head<4>();
    b.t_s += dt;
  }
  const aero::SensorReading r =
      b.sensors->measure(b.k++, static_cast<std::int64_t>(b.t_s * 1e9), b.x, u);
  b.gyro = r.gyro_rad_s;
  for (int i = 0; i < 4; ++i) b.snap.x[i] = b.x[i];
  for (int i = 0; i < 3; ++i) b.snap.gyro_bias_rad_s[i] = b.sensors->gyro_bias_rad_s()[i];
  b.snap.t_s = b.t_s;
}

double wall_s(const Board& b) {
  return std::chrono::duration<double>(Clock::now() - b.opened_at).count();
}

bool valid_other_in(t_uint32 c) {
  return (c >= 3000 && c <= 3002) || (c >= 4000 && c <= 4002) || (c >= 14000 && c <= 14003);
}

t_error check_inputs(const t_uint32* analog, t_uint32 na, const t_uint32* enc, t_uint32 ne,
                     t_uint32 nd, const t_uint32* other, t_uint32 no) {
  if ((na && !analog) || (ne && !enc) || (no && !other) || nd != 0) return kInvalidArgument;
  for (t_uint32 i = 0; i < na; ++i)
    if (analog[i] > 1) return kBadChannel;
  for (t_uint32 i = 0; i < ne; ++i)
    if (enc[i] > 3) return kBadChannel;
  for (t_uint32 i = 0; i < no; ++i)
    if (!valid_other_in(other[i])) return kBadChannel;
  return 0;
}

void fill(const Board& b, const t_uint32* analog, t_uint32 na, const t_uint32* enc, t_uint32 ne,
          const t_uint32* other, t_uint32 no, t_double* abuf, t_int32* ebuf, t_double* obuf) {
  const aero::InputVector u = motor_voltages(b);
  for (t_uint32 i = 0; i < na; ++i) abuf[i] = u[analog[i]] / 8.0;
  for (t_uint32 i = 0; i < ne; ++i) {
    ebuf[i] =
        static_cast<t_int32>(raw_counts(b, enc[i]) - b.zero_raw[enc[i]] + b.set_value[enc[i]]);
  }
  const double s = std::sin(b.x[aero::kPitch]), c = std::cos(b.x[aero::kPitch]);
  for (t_uint32 i = 0; i < no; ++i) {
    const t_uint32 ch = other[i];
    double v = 0.0;
    if (ch >= 3000 && ch <= 3002) v = b.gyro[ch - 3000];
    if (ch == 4000) v = -s;  // specific force of gravity in the pitch-body frame [g]
    if (ch == 4002) v = c;
    if (ch == 14002) v = b.x[aero::kPitchRate] * counts_per_rev(b, 2) / (2 * aero::kPi);
    if (ch == 14003) v = b.x[aero::kYawRate] * counts_per_rev(b, 3) / (2 * aero::kPi);
    obuf[i] = v;
  }
}

void write_state_file(const Board& b) {
  if (b.opt.state_file.empty()) return;
  const std::string tmp = b.opt.state_file + ".tmp";
  if (FILE* f = std::fopen(tmp.c_str(), "w")) {
    std::fprintf(f,
                 "open=%d en0=%d en1=%d v0=%.6g v1=%.6g led=%g,%g,%g closes=%d powered_at_close=%d "
                 "max_v=%.6g\n",
                 b.snap.open, b.snap.enable[0], b.snap.enable[1], b.snap.analog_out_v[0],
                 b.snap.analog_out_v[1], b.snap.led[0], b.snap.led[1], b.snap.led[2], b.snap.closes,
                 b.snap.powered_at_close, b.snap.max_abs_analog_out_v);
    std::fclose(f);
    std::rename(tmp.c_str(), b.opt.state_file.c_str());
  }
}

bool read_fails(Board& b) {
  return b.opt.fail_read_after >= 0 && ++b.reads > b.opt.fail_read_after;
}

}  // namespace

AERO_EXPORT t_error hil_open(const char* card_type, const char* card_identifier, t_card* card) {
  Board& b = board();
  std::lock_guard<std::mutex> lock(b.m);
  if (!card_type || !card_identifier || !card) return kInvalidArgument;
  if (b.open) return kNoBoard;  // one process at a time, as USB boards are
  b.opt = Options::from_env();
  if (b.opt.fail_open || b.opt.board_type != card_type || std::string(card_identifier) != "0")
    return kNoBoard;
  const AeroHilEmuSnapshot old = b.snap;
  b.snap = AeroHilEmuSnapshot{};
  b.snap.opens = old.opens + 1;
  b.snap.closes = old.closes;
  b.snap.open = 1;
  b.model = std::make_unique<aero::PlantModel>(b.plant, "hil emulator");
  b.sensors = std::make_unique<aero::AeroSensors>(b.sensor_config);
  b.x = b.pending_state.value_or(aero::StateVector::Zero());
  b.s << b.x, 0.0, 0.0;
  b.pending_state.reset();
  b.t_s = 0.0;
  b.k = 0;
  b.reads = 0;
  b.task_exists = false;
  for (int i = 0; i < 4; ++i) b.zero_raw[i] = b.set_value[i] = 0;
  b.snap.pitch_counts_per_rev = counts_per_rev(b, 2);
  b.snap.yaw_counts_per_rev = counts_per_rev(b, 3);
  b.opened_at = Clock::now();
  b.open = true;
  advance_to(b, 0.0);
  *card = card_handle();
  return 0;
}

AERO_EXPORT t_error hil_close(t_card card) {
  Board& b = board();
  std::lock_guard<std::mutex> lock(b.m);
  if (!b.open || card != card_handle()) return kInvalidArgument;
  b.snap.powered_at_close = b.snap.enable[0] || b.snap.enable[1] || b.snap.analog_out_v[0] != 0.0 ||
                            b.snap.analog_out_v[1] != 0.0;
  b.open = false;
  b.snap.open = 0;
  b.snap.task_running = 0;
  b.task_exists = false;
  ++b.snap.closes;
  write_state_file(b);
  return 0;
}

AERO_EXPORT t_error hil_set_encoder_counts(t_card card, const t_uint32 channels[], t_uint32 n,
                                           const t_int32 buffer[]) {
  Board& b = board();
  std::lock_guard<std::mutex> lock(b.m);
  if (!b.open || card != card_handle() || (n && (!channels || !buffer))) return kInvalidArgument;
  for (t_uint32 i = 0; i < n; ++i)
    if (channels[i] > 3) return kBadChannel;
  for (t_uint32 i = 0; i < n; ++i) {
    b.zero_raw[channels[i]] = raw_counts(b, channels[i]);
    b.set_value[channels[i]] = buffer[i];
  }
  ++b.snap.encoder_sets;
  return 0;
}

AERO_EXPORT t_error hil_read(t_card card, const t_uint32 analog[], t_uint32 na,
                             const t_uint32 enc[], t_uint32 ne, const t_uint32 digital[],
                             t_uint32 nd, const t_uint32 other[], t_uint32 no, t_double abuf[],
                             t_int32 ebuf[], t_boolean dbuf[], t_double obuf[]) {
  Board& b = board();
  std::lock_guard<std::mutex> lock(b.m);
  if (!b.open || card != card_handle()) return kInvalidArgument;
  if (const t_error r = check_inputs(analog, na, enc, ne, nd, other, no)) return r;
  if ((na && !abuf) || (ne && !ebuf) || (no && !obuf)) return kInvalidArgument;
  if (read_fails(b)) return kDeviceRemoved;
  if (!b.snap.task_running)
    advance_to(b, b.opt.realtime ? std::max(b.t_s, wall_s(b)) : b.t_s + b.opt.poll_period_s);
  fill(b, analog, na, enc, ne, other, no, abuf, ebuf, obuf);
  ++b.snap.polled_reads;
  return 0;
}

AERO_EXPORT t_error hil_read_encoder(t_card card, const t_uint32 ch[], t_uint32 n, t_int32 buf[]) {
  return hil_read(card, nullptr, 0, ch, n, nullptr, 0, nullptr, 0, nullptr, buf, nullptr, nullptr);
}
AERO_EXPORT t_error hil_read_analog(t_card card, const t_uint32 ch[], t_uint32 n, t_double buf[]) {
  return hil_read(card, ch, n, nullptr, 0, nullptr, 0, nullptr, 0, buf, nullptr, nullptr, nullptr);
}
AERO_EXPORT t_error hil_read_other(t_card card, const t_uint32 ch[], t_uint32 n, t_double buf[]) {
  return hil_read(card, nullptr, 0, nullptr, 0, nullptr, 0, ch, n, nullptr, nullptr, nullptr, buf);
}

AERO_EXPORT t_error hil_write_analog(t_card card, const t_uint32 ch[], t_uint32 n,
                                     const t_double buf[]) {
  Board& b = board();
  std::lock_guard<std::mutex> lock(b.m);
  if (!b.open || card != card_handle() || (n && (!ch || !buf))) return kInvalidArgument;
  for (t_uint32 i = 0; i < n; ++i)
    if (ch[i] > 1) return kBadChannel;
  for (t_uint32 i = 0; i < n; ++i) {
    if (!b.snap.task_running && b.opt.realtime) advance_to(b, std::max(b.t_s, wall_s(b)));
    b.snap.analog_out_v[ch[i]] = buf[i];
    b.snap.max_abs_analog_out_v = std::max(b.snap.max_abs_analog_out_v, std::fabs(buf[i]));
  }
  ++b.snap.analog_writes;
  write_state_file(b);
  return 0;
}

#ifndef AERO_HIL_EMU_WITHOUT_WRITE_DIGITAL
AERO_EXPORT t_error hil_write_digital(t_card card, const t_uint32 lines[], t_uint32 n,
                                      const t_boolean buf[]) {
  Board& b = board();
  std::lock_guard<std::mutex> lock(b.m);
  if (!b.open || card != card_handle() || (n && (!lines || !buf))) return kInvalidArgument;
  for (t_uint32 i = 0; i < n; ++i)
    if (lines[i] > 1) return kBadChannel;
  for (t_uint32 i = 0; i < n; ++i) b.snap.enable[lines[i]] = buf[i] != 0;
  ++b.snap.digital_writes;
  write_state_file(b);
  return 0;
}
#endif

AERO_EXPORT t_error hil_write_other(t_card card, const t_uint32 ch[], t_uint32 n,
                                    const t_double buf[]) {
  Board& b = board();
  std::lock_guard<std::mutex> lock(b.m);
  if (!b.open || card != card_handle() || (n && (!ch || !buf))) return kInvalidArgument;
  for (t_uint32 i = 0; i < n; ++i)
    if (ch[i] < 11000 || ch[i] > 11002) return kBadChannel;
  for (t_uint32 i = 0; i < n; ++i) b.snap.led[ch[i] - 11000] = std::max(0.0, std::min(1.0, buf[i]));
  ++b.snap.other_writes;
  write_state_file(b);
  return 0;
}

AERO_EXPORT t_error hil_task_create_reader(t_card card, t_uint32 samples_in_buffer,
                                           const t_uint32 analog[], t_uint32 na,
                                           const t_uint32 enc[], t_uint32 ne,
                                           const t_uint32 digital[], t_uint32 nd,
                                           const t_uint32 other[], t_uint32 no, t_task* task) {
  Board& b = board();
  std::lock_guard<std::mutex> lock(b.m);
  if (!b.open || card != card_handle() || !task || samples_in_buffer == 0) return kInvalidArgument;
  if (b.opt.no_task) return kNotSupported;
  if (b.task_exists || na > 8 || ne > 8 || no > 16) return kInvalidArgument;
  if (const t_error r = check_inputs(analog, na, enc, ne, nd, other, no)) return r;
  std::copy(analog, analog + na, b.task_analog);
  std::copy(enc, enc + ne, b.task_encoder);
  std::copy(other, other + no, b.task_other);
  b.task_n_analog = na;
  b.task_n_encoder = ne;
  b.task_n_other = no;
  b.task_exists = true;
  b.snap.task_created++;
  b.snap.task_buffer_samples = samples_in_buffer;
  *task = task_handle();
  return 0;
}

AERO_EXPORT t_error hil_task_start(t_task task, t_clock clock, t_double frequency,
                                   t_uint32 num_samples) {
  Board& b = board();
  std::lock_guard<std::mutex> lock(b.m);
  if (!b.task_exists || task != task_handle() || !(frequency > 0.0)) return kInvalidArgument;
  if (b.snap.task_running) return kTaskState;
  if (clock != kHardwareClock0) return kNotSupported;  // the AERO has one hardware clock
  if (b.opt.realtime) advance_to(b, std::max(b.t_s, wall_s(b)));
  b.task_t0_s = b.t_s;
  b.task_started_at = Clock::now();
  b.snap.task_running = 1;
  b.snap.task_frequency_hz = frequency;
  b.snap.task_clock = clock;
  b.snap.task_samples = 0;
  return 0;
}

AERO_EXPORT t_int hil_task_read(t_task task, t_uint32 num_samples, t_double abuf[], t_int32 ebuf[],
                                t_boolean dbuf[], t_double obuf[]) {
  Board& b = board();
  for (t_uint32 i = 0; i < num_samples; ++i) {
    Clock::time_point due;
    {
      std::lock_guard<std::mutex> lock(b.m);
      if (!b.task_exists || task != task_handle()) return kInvalidArgument;
      if (!b.snap.task_running) return kTaskState;
      if (read_fails(b)) return kDeviceRemoved;
      const double period_s = 1.0 / b.snap.task_frequency_hz;
      due = b.task_started_at +
            std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(
                period_s * static_cast<double>(b.snap.task_samples + 1)));
      // The board's buffer holds task_buffer_samples: a reader further behind loses samples.
      const double behind = std::chrono::duration<double>(Clock::now() - due).count() / period_s;
      if (b.opt.realtime && behind > b.snap.task_buffer_samples) {
        b.snap.task_running = 0;
        return kBufferOverflow;
      }
    }
    if (b.opt.realtime) std::this_thread::sleep_until(due);
    std::lock_guard<std::mutex> lock(b.m);
    if (!b.snap.task_running) return kTaskState;
    const double period_s = 1.0 / b.snap.task_frequency_hz;
    advance_to(b, b.task_t0_s + period_s * static_cast<double>(b.snap.task_samples + 1));
    fill(b, b.task_analog, b.task_n_analog, b.task_encoder, b.task_n_encoder, b.task_other,
         b.task_n_other, abuf ? abuf + i * b.task_n_analog : nullptr,
         ebuf ? ebuf + i * b.task_n_encoder : nullptr, obuf ? obuf + i * b.task_n_other : nullptr);
    ++b.snap.task_samples;
  }
  return static_cast<t_int>(num_samples);
}

AERO_EXPORT t_error hil_task_stop(t_task task) {
  Board& b = board();
  std::lock_guard<std::mutex> lock(b.m);
  if (!b.task_exists || task != task_handle()) return kInvalidArgument;
  b.snap.task_running = 0;
  return 0;
}

AERO_EXPORT t_error hil_task_delete(t_task task) {
  Board& b = board();
  std::lock_guard<std::mutex> lock(b.m);
  if (!b.task_exists || task != task_handle()) return kInvalidArgument;
  b.task_exists = false;
  b.snap.task_running = 0;
  b.snap.task_deleted++;
  return 0;
}

AERO_EXPORT t_error msg_get_error_messageA(const t_char* locale, t_error code, t_char* buffer,
                                           std::size_t size) {
  if (!buffer || size == 0) return kInvalidArgument;
  const char* text = message_of(code);
  std::snprintf(buffer, size, "%s", text ? text : "Unknown error (emulated AERO).");
  return text ? 0 : kInvalidArgument;
}

AERO_EXPORT t_error msg_get_error_message(const t_char* locale, t_error code, t_char* buffer,
                                          std::size_t size) {
  return msg_get_error_messageA(locale, code, buffer, size);
}

AERO_EXPORT int aero_hil_emu_snapshot(AeroHilEmuSnapshot* out) {
  Board& b = board();
  std::lock_guard<std::mutex> lock(b.m);
  *out = b.snap;
  return 0;
}

AERO_EXPORT void aero_hil_emu_configure(const aero::PlantParams* plant,
                                        const aero::AeroSensorConfig* sensors) {
  Board& b = board();
  std::lock_guard<std::mutex> lock(b.m);
  b.plant = plant ? *plant : aero::thesis_rigid_params();
  b.sensor_config = sensors ? *sensors : aero::AeroSensorConfig{};
}

AERO_EXPORT void aero_hil_emu_set_state(const double x[4]) {
  Board& b = board();
  std::lock_guard<std::mutex> lock(b.m);
  const aero::StateVector s(x[0], x[1], x[2], x[3]);
  if (!b.open) {
    b.pending_state = s;
    return;
  }
  b.x = s;
  b.s.head<4>() = s;
  for (int i = 0; i < 4; ++i) b.snap.x[i] = s[i];
}

// The exported functions have exactly the API's types (a mismatch would not compile).
static_assert(std::is_same_v<decltype(&hil_open), HilOpenFn>);
static_assert(std::is_same_v<decltype(&hil_close), HilCloseFn>);
static_assert(std::is_same_v<decltype(&hil_set_encoder_counts), HilSetEncoderCountsFn>);
static_assert(std::is_same_v<decltype(&hil_read), HilReadFn>);
static_assert(std::is_same_v<decltype(&hil_write_analog), HilWriteAnalogFn>);
#ifndef AERO_HIL_EMU_WITHOUT_WRITE_DIGITAL
static_assert(std::is_same_v<decltype(&hil_write_digital), HilWriteDigitalFn>);
#endif
static_assert(std::is_same_v<decltype(&hil_write_other), HilWriteOtherFn>);
static_assert(std::is_same_v<decltype(&hil_task_create_reader), HilTaskCreateReaderFn>);
static_assert(std::is_same_v<decltype(&hil_task_start), HilTaskStartFn>);
static_assert(std::is_same_v<decltype(&hil_task_read), HilTaskReadFn>);
static_assert(std::is_same_v<decltype(&hil_task_stop), HilTaskStopFn>);
static_assert(std::is_same_v<decltype(&hil_task_delete), HilTaskDeleteFn>);
static_assert(std::is_same_v<decltype(&msg_get_error_messageA), MsgGetErrorMessageFn>);
