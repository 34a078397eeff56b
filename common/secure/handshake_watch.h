#pragma once
// Which DDS-Security handshake has gone on too long. Fast DDS 2.9.1 can leave the handshake of
// two participants that discovered each other at about the same instant stuck for good, with
// neither side refusing (docs/DESIGN.md, "Started a moment apart"): it starts a handshake only
// when it first discovers a participant. A new participant is discovered afresh, so a process
// that has not begun its part of the run starts again as one (service::run_main) when this
// says a handshake of its participant is stuck. Pure: the caller gives the times.
#include <array>
#include <chrono>
#include <cstdint>
#include <map>
#include <optional>
#include <string>

namespace aero::secure {

class HandshakeWatch {
 public:
  using Prefix = std::array<std::uint8_t, 12>;  // a participant's GUID prefix
  using Time = std::chrono::steady_clock::time_point;
  struct Stuck {
    std::string peer;  // the name it announced
    double waited_s;
  };

  explicit HandshakeWatch(double stuck_after_s) : stuck_after_s_(stuck_after_s) {}

  void set_own(const Prefix& own) { own_ = own; }
  // Discovery told of a participant: its handshake begins. Again for the same one: no change.
  void discovered(const Prefix& peer, const std::string& name, Time t);
  // Authorized or refused: either way its handshake ended. A refusal is not stuck; it is said
  // in the log and the process goes on without that peer.
  void concluded(const Prefix& peer);
  void removed(const Prefix& peer);

  // A peer discovered and neither authorized nor refused for longer than its wait, the longest
  // waiting first. The wait is stuck_after_s when our prefix is the greater and twice that
  // otherwise: of a stuck pair one side starts again first, and the other then sees its peer
  // removed rather than starting again too.
  std::optional<Stuck> stuck(Time now) const;

 private:
  struct Peer {
    std::string name;
    Time discovered_at;
    bool concluded = false;
  };
  double stuck_after_s_;
  std::optional<Prefix> own_;
  std::map<Prefix, Peer> peers_;
};

}  // namespace aero::secure
