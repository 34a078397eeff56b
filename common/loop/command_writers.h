#pragma once
// One writer per controller id, secured or not. A command counts only as its writer's own id
// (command_authority.h); with DDS-Security only the id's certificate can write in its
// partition, without it anyone can. Of the writers bound to one id, the first heard from is
// taken; a second one (a second lab machine running "cascade" on the same domain, a stolen key,
// a stranger) is ignored and counted by writer, so the plant never mixes two writers' commands
// under one id and the run says who it was.
//
// A new writer takes over only from one that has left the domain or has said nothing for
// kTakeOverAfter_ns: a controller restarted after kill -9 answers within a second (compose
// restarts it at once), before the dead writer's lease (3 s) has ended, and is no second
// writer; no process starts and is discovered in 100 ms. Two writers that both write are one
// too many, whichever came first: the loop asks each controller for a command every period
// (2 ms in real time, well under 1 ms in lockstep), so the one taken is silent that long only
// when the whole loop is (a stall), and if the other gets in then, the first is the second
// from then on and is counted.
//
// Pure logic: writers are opaque 16-byte ids (a DDS GUID); the time and whether a writer is
// still in the domain come from the caller.
#include <cstdint>
#include <map>
#include <string>
#include <utility>

#include "aero/loop/sole_writer.h"

namespace aero::loop {

class CommandWriters {
 public:
  static constexpr std::int64_t kTakeOverAfter_ns = 100'000'000;

  enum class Verdict {
    kTaken,         // from the id's writer
    kNewWriter,     // the first of the id, or one after the last left or fell silent: taken
    kIgnoredFirst,  // the first sample of a second writer of the id
    kIgnored,       // a later one
  };
  static bool taken(Verdict v) { return v == Verdict::kTaken || v == Verdict::kNewWriter; }

  // A command of `id` from `writer` at now_ns (any monotonic clock); present(w): whether
  // writer w is still in the domain, asked only of the id's writer when another writes.
  template <class Present>
  Verdict admit(const std::string& id, const WriterId& writer, std::int64_t now_ns,
                Present&& present) {
    Slot& s = slots_[id];
    if (s.has_writer && s.writer == writer) {
      s.heard_ns = now_ns;
      return Verdict::kTaken;
    }
    const bool gone =
        s.has_writer && (now_ns - s.heard_ns >= kTakeOverAfter_ns || !present(s.writer));
    if (!s.has_writer || gone) {
      s = Slot{true, writer, now_ns};
      return Verdict::kNewWriter;
    }
    return ignored_[{id, writer}]++ == 0 ? Verdict::kIgnoredFirst : Verdict::kIgnored;
  }

  // Samples ignored, by (id, writer).
  const std::map<std::pair<std::string, WriterId>, std::uint64_t>& ignored() const {
    return ignored_;
  }

 private:
  struct Slot {
    bool has_writer = false;
    WriterId writer{};
    std::int64_t heard_ns = 0;
  };
  std::map<std::string, Slot> slots_;
  std::map<std::pair<std::string, WriterId>, std::uint64_t> ignored_;
};

// A writer's id as 32 hex digits, for the log and summary.json.
inline std::string writer_hex(const WriterId& w) {
  static const char* const kDigits = "0123456789abcdef";
  std::string out;
  out.reserve(32);
  for (const std::uint8_t b : w) {
    out += kDigits[b >> 4];
    out += kDigits[b & 0xf];
  }
  return out;
}

}  // namespace aero::loop
