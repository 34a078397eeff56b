#pragma once
// How a loop's samples go out to Foxglove and the field's tools, in one place: the MCAP export
// (tools/cli/mcap_export.h) and the live Foxglove server (services/watch) both use it.
//
//   - schema: idl/aero.idl itself (embedded at build time), schema encoding "omgidl", named by
//     the sample's IDL type ("aero::msg::Sensors"); messages are the samples' CDR bytes
//     (message encoding "cdr"). So the IDL stays the only definition of a sample;
//   - channel: the topic, and one per controller for the keyed command topic
//     ("aero/command/lqr"), so each controller is its own series;
//   - time: the plant time of the sample (t_ns; k × period for commands and status, which
//     carry none; the step's start for a setpoint), so a run's timeline starts at 0.
#include <cstdint>
#include <string>

namespace aero::log {

inline constexpr const char* kSchemaEncoding = "omgidl";
inline constexpr const char* kMessageEncoding = "cdr";

// idl/aero.idl as text.
const std::string& idl_text();

// The IDL type of a topic's samples ("aero::msg::Sensors"), or "" for a topic that has no
// channel (aero/peers, aero/select: the loop's own bookkeeping and requests).
std::string idl_type_of(const std::string& topic);

// The channel a sample of `topic` from `writer` goes out on (the writer is the controller id
// for aero/command).
std::string channel_of(const std::string& topic, const std::string& writer);

// The plant time of a sample, in ns from the start of the run (never negative).
std::uint64_t plant_time_ns(const std::string& topic, std::int64_t t_ns, std::uint64_t k,
                            std::int64_t period_ns);

}  // namespace aero::log
