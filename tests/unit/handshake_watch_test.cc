#include "aero/secure/handshake_watch.h"

#include <gtest/gtest.h>

namespace aero::secure {
namespace {

using std::chrono::milliseconds;
using Prefix = HandshakeWatch::Prefix;

const HandshakeWatch::Time t0{};
const Prefix low{1}, mid{5}, high{9};

TEST(HandshakeWatch, AHandshakeWithoutVerdictIsStuckOnceItsWaitIsOver) {
  HandshakeWatch w(5.0);
  w.set_own(mid);
  w.discovered(low, "aero_plant", t0);
  EXPECT_FALSE(w.stuck(t0 + milliseconds(5000)));
  const auto s = w.stuck(t0 + milliseconds(5001));
  ASSERT_TRUE(s);
  EXPECT_EQ(s->peer, "aero_plant");
  EXPECT_NEAR(s->waited_s, 5.001, 1e-9);
}

TEST(HandshakeWatch, OfAStuckPairTheSmallerPrefixWaitsTwiceAsLong) {
  HandshakeWatch w(5.0);
  w.set_own(mid);
  w.discovered(high, "aero_estimator", t0);
  EXPECT_FALSE(w.stuck(t0 + milliseconds(9999)));
  EXPECT_TRUE(w.stuck(t0 + milliseconds(10001)));
}

TEST(HandshakeWatch, AVerdictEitherWayEndsIt) {
  HandshakeWatch w(5.0);
  w.set_own(mid);
  w.discovered(low, "aero_plant", t0);
  w.discovered(high, "stranger", t0);
  w.concluded(low);   // authorized
  w.concluded(high);  // refused: said in the log, never a reason to start again
  EXPECT_FALSE(w.stuck(t0 + milliseconds(60000)));
}

TEST(HandshakeWatch, APeerThatLeftIsForgotten) {
  HandshakeWatch w(5.0);
  w.set_own(mid);
  w.discovered(low, "aero_plant", t0);
  w.removed(low);
  EXPECT_FALSE(w.stuck(t0 + milliseconds(60000)));
}

TEST(HandshakeWatch, DiscoveredAgainKeepsTheFirstTime) {
  HandshakeWatch w(5.0);
  w.set_own(mid);
  w.discovered(low, "aero_plant", t0);
  w.discovered(low, "aero_plant", t0 + milliseconds(4000));  // its QoS changed
  EXPECT_TRUE(w.stuck(t0 + milliseconds(5001)));
}

TEST(HandshakeWatch, AVerdictBeforeTheDiscoveryStillCounts) {
  HandshakeWatch w(5.0);
  w.set_own(mid);
  w.concluded(low);
  w.discovered(low, "aero_plant", t0);
  EXPECT_FALSE(w.stuck(t0 + milliseconds(60000)));
}

TEST(HandshakeWatch, NamesTheLongestWaitingPeer) {
  HandshakeWatch w(1.0);
  w.set_own(high);
  w.discovered(low, "aero_plant", t0 + milliseconds(500));
  w.discovered(mid, "aero_recorder", t0);
  const auto s = w.stuck(t0 + milliseconds(3000));
  ASSERT_TRUE(s);
  EXPECT_EQ(s->peer, "aero_recorder");
}

TEST(HandshakeWatch, WithoutItsOwnPrefixItWaitsTheLongerWait) {
  HandshakeWatch w(1.0);
  w.discovered(low, "aero_plant", t0);
  EXPECT_FALSE(w.stuck(t0 + milliseconds(1999)));
  EXPECT_TRUE(w.stuck(t0 + milliseconds(2001)));
}

}  // namespace
}  // namespace aero::secure
