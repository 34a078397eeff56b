#include "aero/secure/handshake_watch.h"

namespace aero::secure {

void HandshakeWatch::discovered(const Prefix& peer, const std::string& name, Time t) {
  peers_.try_emplace(peer, Peer{name, t, false});
}

void HandshakeWatch::concluded(const Prefix& peer) {
  // Fast DDS tells of the discovery first; a verdict without one still ends the handshake.
  peers_.try_emplace(peer, Peer{"", Time{}, true}).first->second.concluded = true;
}

void HandshakeWatch::removed(const Prefix& peer) { peers_.erase(peer); }

std::optional<HandshakeWatch::Stuck> HandshakeWatch::stuck(Time now) const {
  std::optional<Stuck> longest;
  for (const auto& [prefix, peer] : peers_) {
    if (peer.concluded) continue;
    const double waited_s = std::chrono::duration<double>(now - peer.discovered_at).count();
    const bool first_to_go = own_ && *own_ > prefix;
    const double wait_s = first_to_go ? stuck_after_s_ : 2 * stuck_after_s_;
    if (waited_s > wait_s && (!longest || waited_s > longest->waited_s)) {
      longest = Stuck{peer.name, waited_s};
    }
  }
  return longest;
}

}  // namespace aero::secure
