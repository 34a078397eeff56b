#pragma once
// A reader's guard for a stream with one writer in a correct run (loop/sole_writer.h): the
// estimator's sensors from the plant, the controllers' state from the estimator and applied
// input from the plant, the status every process follows. Samples of any other writer are
// ignored, counted, and said once per writer.
#include <spdlog/spdlog.h>

#include <string>

#include "aero/dds/participant.h"
#include "aero/loop/sole_writer.h"

namespace aero::dds {

class OneWriter {
 public:
  // `stream`: what it is, for the log ("aero/sensors from the plant").
  OneWriter(const Participant& p, std::string stream)
      : participant_(p), stream_(std::move(stream)) {}

  // True when the sample is from the stream's writer and is to be taken.
  bool admit(const fdds::SampleInfo& info) {
    const bool present = sole_.current() && participant_.writer_present(*sole_.current());
    const auto verdict = sole_.admit(writer_of(info), present);
    if (verdict == loop::SoleWriter::Verdict::kNewWriter && sole_.writers_taken() > 1) {
      spdlog::info("{}: the writer changed (the last one left the domain)", stream_);
    } else if (verdict == loop::SoleWriter::Verdict::kIgnoredFirst) {
      spdlog::warn("{}: ignoring a second writer while the first is there ({} writers ignored)",
                   stream_, sole_.ignored_writers());
    }
    return loop::SoleWriter::taken(verdict);
  }
  std::uint64_t ignored_samples() const { return sole_.ignored_samples(); }
  std::size_t ignored_writers() const { return sole_.ignored_writers(); }
  const std::string& stream() const { return stream_; }

 private:
  const Participant& participant_;
  std::string stream_;
  loop::SoleWriter sole_;
};

}  // namespace aero::dds
