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
  // `stream`: what it is, for the log ("aero/sensors from the plant"); `process`: the name the
  // writer's participant must have ("aero_plant").
  OneWriter(const Participant& p, std::string stream, std::string process)
      : participant_(p), stream_(std::move(stream)), process_(std::move(process)) {}

  // True when the sample is from the stream's writer and is to be taken.
  bool admit(const fdds::SampleInfo& info) {
    const loop::WriterId id = writer_of(info);
    // Every sample but the first of the stream's writer comes this way: no lookup.
    if (sole_.current() && *sole_.current() == id) return true;
    const auto writer = participant_.remote_writer(id);
    const bool of_the_process = writer && writer->participant == process_;
    const bool present = sole_.current() && participant_.writer_present(*sole_.current());
    const auto verdict = sole_.admit(id, of_the_process, present);
    if (verdict == loop::SoleWriter::Verdict::kNewWriter && sole_.writers_taken() > 1) {
      spdlog::info("{}: the writer changed (the last one left the domain)", stream_);
    } else if (verdict == loop::SoleWriter::Verdict::kIgnoredFirst) {
      spdlog::warn("{}: ignoring a writer of participant '{}' ({} writers ignored so far)", stream_,
                   writer ? writer->participant : std::string("?"), sole_.ignored_writers());
    }
    return loop::SoleWriter::taken(verdict);
  }
  std::uint64_t ignored_samples() const { return sole_.ignored_samples(); }
  std::size_t ignored_writers() const { return sole_.ignored_writers(); }
  const std::string& stream() const { return stream_; }

 private:
  const Participant& participant_;
  std::string stream_, process_;
  loop::SoleWriter sole_;
};

}  // namespace aero::dds
