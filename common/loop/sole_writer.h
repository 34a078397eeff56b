#pragma once
// A stream that has one writer in a correct run (the plant's sensors and status, the
// estimator's state): its reader takes samples from one writer at a time, of the process the
// stream comes from, and ignores and counts every other. Of the writers of that process, the
// first heard from is taken; it stays until it has left the domain (a restarted estimator is a
// new writer, taken once the old one is gone). Which process a writer belongs to is what its
// participant says of itself: with DDS-Security only the certified role can write the topic at
// all; without it a third party that names itself as ours is not told apart (docs/DESIGN.md,
// "DDS-Security").
//
// Pure logic: writers are opaque 16-byte ids (a DDS GUID); whether the current one is still
// there comes from the caller.
#include <array>
#include <cstdint>
#include <optional>
#include <set>

namespace aero::loop {

using WriterId = std::array<std::uint8_t, 16>;

class SoleWriter {
 public:
  enum class Verdict {
    kTaken,         // from the stream's writer
    kNewWriter,     // from the first writer, or a new one after the last left: taken
    kIgnoredFirst,  // the first sample of another writer while the stream's is there
    kIgnored,       // a later sample of such a writer
  };

  // A sample from `writer`; `of_the_process`: whether the writer belongs to the process the
  // stream comes from; `current_present`: whether the writer taken so far is still in the
  // domain (not looked at when there is none yet).
  Verdict admit(const WriterId& writer, bool of_the_process, bool current_present) {
    if (of_the_process && current_ && *current_ == writer) return Verdict::kTaken;
    if (of_the_process && (!current_ || !current_present)) {
      current_ = writer;
      ++writers_taken_;
      return Verdict::kNewWriter;
    }
    ++ignored_samples_;
    return others_.insert(writer).second ? Verdict::kIgnoredFirst : Verdict::kIgnored;
  }

  static bool taken(Verdict v) { return v == Verdict::kTaken || v == Verdict::kNewWriter; }

  const std::optional<WriterId>& current() const { return current_; }
  std::uint64_t ignored_samples() const { return ignored_samples_; }
  std::size_t ignored_writers() const { return others_.size(); }  // distinct ones
  std::uint64_t writers_taken() const { return writers_taken_; }

 private:
  std::optional<WriterId> current_;
  std::uint64_t ignored_samples_ = 0, writers_taken_ = 0;
  std::set<WriterId> others_;
};

}  // namespace aero::loop
