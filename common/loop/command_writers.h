#pragma once
// One writer per controller id, secured or not. A command counts only as its writer's own id
// (command_authority.h); with DDS-Security only the id's certificate can write in its
// partition, without it anyone can. Of the writers bound to one id, the first heard from is
// taken; a second one (a second lab machine running "cascade" on the same domain, a stolen key,
// a stranger) is ignored and counted by writer, so the plant never mixes two writers' commands
// under one id and the run says who it was.
//
// A new writer takes over from one that has left the domain, or that has owed an answer for
// kTakeOverAfter_ns: a period after its newest command opened that long ago and it has not
// answered. That is a controller restarted after kill -9, which answers within a second
// (compose restarts it at once), before the dead writer's 3 s lease ends: it is no second
// writer. Two writers that both write are one too many, whichever came first: a writer that
// wrote while the id's writer still answered (a period the id's writer answered at or after
// the other's first sample) takes over only once the id's writer has left, never because it
// owes an answer: on a loaded machine the id's own controller can owe one for 100 ms and more,
// and the second would then take the id from it. Silence alone does not make one give way
// either, since the whole loop is silent while the plant waits (for the recorder, in lockstep),
// and neither owes anything then.
//
// The plant's word is the last: a reader that decides on its own (the recorder) can have heard
// the two in the other order. When the plant says which writer of an id it ignores, the reader
// takes that writer for second too (ignored_by_plant), and the id's other writer binds on its
// next sample.
//
// Pure logic: writers are opaque 16-byte ids (a DDS GUID); the time, when each period opened
// (its sensors went out, or came in) and whether a writer is still in the domain come from
// the caller.
#include <algorithm>
#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>

#include "aero/loop/sole_writer.h"

namespace aero::loop {

class CommandWriters {
 public:
  static constexpr std::int64_t kTakeOverAfter_ns = 100'000'000;
  static constexpr std::size_t kPeriodsKept = 256;

  enum class Verdict {
    kTaken,         // from the id's writer
    kNewWriter,     // the first of the id, or one after the last left or stopped answering
    kIgnoredFirst,  // the first sample of a second writer of the id
    kIgnored,       // a later one
  };
  static bool taken(Verdict v) { return v == Verdict::kTaken || v == Verdict::kNewWriter; }

  // Period k opened at now_ns (any monotonic clock, the one admit() is given).
  void opened(std::uint64_t k, std::int64_t now_ns) {
    Opened& o = opened_[k % kPeriodsKept];
    if (o.k == k && o.has) return;
    o = Opened{k, now_ns, true};
    newest_opened_ = std::max(newest_opened_, k);
  }

  // A command of `id` for period k from `writer` at now_ns; present(w): whether writer w is
  // still in the domain, asked only of the id's writer when another writes.
  template <class Present>
  Verdict admit(const std::string& id, const WriterId& writer, std::uint64_t k, std::int64_t now_ns,
                Present&& present) {
    Slot& s = slots_[id];
    if (s.has_writer && s.writer == writer) {
      s.newest_k = std::max(s.newest_k, k);
      ++s.taken;
      return Verdict::kTaken;
    }
    if (by_plant_.count({id, writer}) != 0) {
      ++ignored_[{id, writer}];
      return Verdict::kIgnored;
    }
    const auto first = first_ignored_k_.find({id, writer});
    const bool wrote_beside = first != first_ignored_k_.end() && s.newest_k >= first->second;
    if (!s.has_writer || !present(s.writer) || (!wrote_beside && owes_since_long(s, now_ns))) {
      s = Slot{true, writer, k, 1};
      return Verdict::kNewWriter;
    }
    first_ignored_k_.emplace(std::make_pair(id, writer), k);
    return ignored_[{id, writer}]++ == 0 ? Verdict::kIgnoredFirst : Verdict::kIgnored;
  }

  // The plant ignores `writer` as a second writer of `id`: from now on so does this reader. If
  // it is the writer bound here, the samples taken from it count as ignored, and the id's other
  // writers, ignored here so far, are no longer: the first to write again binds. Returns
  // whether it was the writer bound here (the reader heard the two in the other order).
  bool ignored_by_plant(const std::string& id, const WriterId& writer) {
    if (!by_plant_.insert({id, writer}).second) return false;
    Slot& s = slots_[id];
    std::uint64_t& n = ignored_[{id, writer}];
    if (!s.has_writer || s.writer != writer) return false;
    n += s.taken;
    s = Slot();
    for (auto it = ignored_.begin(); it != ignored_.end();) {
      const bool other = it->first.first == id && it->first.second != writer;
      if (other) first_ignored_k_.erase(it->first);
      it = other ? ignored_.erase(it) : std::next(it);
    }
    return true;
  }

  // Whether the plant said it ignores `writer` under `id`.
  bool plant_ignores(const std::string& id, const WriterId& writer) const {
    return by_plant_.count({id, writer}) != 0;
  }

  // Samples ignored, by (id, writer).
  const std::map<std::pair<std::string, WriterId>, std::uint64_t>& ignored() const {
    return ignored_;
  }

 private:
  struct Slot {
    bool has_writer = false;
    WriterId writer{};
    std::uint64_t newest_k = 0;
    std::uint64_t taken = 0;  // samples taken from it
  };
  struct Opened {
    std::uint64_t k = 0;
    std::int64_t ns = 0;
    bool has = false;
  };
  // The first period after the writer's newest that is known to have opened, opened
  // kTakeOverAfter_ns ago or longer.
  bool owes_since_long(const Slot& s, std::int64_t now_ns) const {
    const std::uint64_t oldest =
        newest_opened_ >= kPeriodsKept ? newest_opened_ - kPeriodsKept + 1 : 0;
    for (std::uint64_t p = std::max(s.newest_k + 1, oldest); p <= newest_opened_; ++p) {
      const Opened& o = opened_[p % kPeriodsKept];
      if (o.has && o.k == p) return now_ns - o.ns >= kTakeOverAfter_ns;
    }
    return false;
  }

  std::map<std::string, Slot> slots_;
  std::map<std::pair<std::string, WriterId>, std::uint64_t> ignored_;
  // The period of each ignored writer's first sample.
  std::map<std::pair<std::string, WriterId>, std::uint64_t> first_ignored_k_;
  // The writers the plant said it ignores, with their id.
  std::set<std::pair<std::string, WriterId>> by_plant_;
  std::array<Opened, kPeriodsKept> opened_{};
  std::uint64_t newest_opened_ = 0;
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

// The writer of 32 hex digits (writer_hex's), as the plant's events name it; none if it is not.
inline std::optional<WriterId> writer_of_hex(const std::string& hex) {
  if (hex.size() != 32) return std::nullopt;
  const auto digit = [](char c) {
    return c >= '0' && c <= '9' ? c - '0' : c >= 'a' && c <= 'f' ? c - 'a' + 10 : -1;
  };
  WriterId w{};
  for (std::size_t i = 0; i < w.size(); ++i) {
    const int hi = digit(hex[2 * i]), lo = digit(hex[2 * i + 1]);
    if (hi < 0 || lo < 0) return std::nullopt;
    w[i] = static_cast<std::uint8_t>(hi << 4 | lo);
  }
  return w;
}

}  // namespace aero::loop
