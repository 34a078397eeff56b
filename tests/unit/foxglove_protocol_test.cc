// The Foxglove WebSocket protocol's messages (common/foxglove/ws_protocol.h) and the rig's 3D
// messages (common/foxglove/rig_scene.h), against the specification's layouts.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <nlohmann/json.hpp>

#include "aero/foxglove/rig_scene.h"
#include "aero/foxglove/ws_protocol.h"

namespace aero::foxglove {
namespace {

using nlohmann::json;

std::uint64_t le(const std::string& s, std::size_t at, int bytes) {
  std::uint64_t v = 0;
  for (int i = 0; i < bytes; ++i)
    v |= std::uint64_t(static_cast<unsigned char>(s[at + i])) << (8 * i);
  return v;
}

TEST(FoxgloveProtocol, MessageDataIsOpcodeSubscriptionTimeThenThePayloadAsIs) {
  const std::string payload("\x00\x01\x00\x00\xff", 5);
  const std::string m = message_data(7, 1'234'567'890'123ull, payload);
  ASSERT_EQ(m.size(), 1u + 4 + 8 + payload.size());
  EXPECT_EQ(m[0], 0x01);
  EXPECT_EQ(le(m, 1, 4), 7u);
  EXPECT_EQ(le(m, 5, 8), 1'234'567'890'123ull);
  EXPECT_EQ(m.substr(13), payload);
  const std::string t = time(42);
  ASSERT_EQ(t.size(), 9u);
  EXPECT_EQ(t[0], 0x02);
  EXPECT_EQ(le(t, 1, 8), 42u);
}

TEST(FoxgloveProtocol, AdvertiseCarriesTheSchemaAndItsEncoding) {
  const json j = json::parse(
      advertise({{3, "aero/sensors", "cdr", "aero::msg::Sensors", "module aero {};", "omgidl"}}));
  EXPECT_EQ(j["op"], "advertise");
  ASSERT_EQ(j["channels"].size(), 1u);
  EXPECT_EQ(j["channels"][0]["id"], 3);
  EXPECT_EQ(j["channels"][0]["encoding"], "cdr");
  EXPECT_EQ(j["channels"][0]["schemaEncoding"], "omgidl");
  EXPECT_EQ(j["channels"][0]["schema"], "module aero {};");
  EXPECT_EQ(json::parse(unadvertise({3, 4}))["channelIds"], json({3, 4}));
  const json s = json::parse(status(StatusLevel::kWarning, "k=5: \"lqr\" failed over", "x"));
  EXPECT_EQ(s["level"], 1);
  EXPECT_EQ(s["message"], "k=5: \"lqr\" failed over");
  EXPECT_EQ(s["id"], "x");
}

TEST(FoxgloveProtocol, ServerInfoOffersClientPublishOnlyWhenAsked) {
  const json ro = json::parse(server_info("aero_watch", {"time"}, {}, {{"mode", "lockstep"}}, "1"));
  EXPECT_EQ(ro["capabilities"], json({"time"}));
  EXPECT_FALSE(ro.contains("supportedEncodings"));
  const json op =
      json::parse(server_info("aero_watch", {"time", "clientPublish"}, {"json"}, {}, "1"));
  EXPECT_EQ(op["supportedEncodings"], json({"json"}));
}

TEST(FoxgloveProtocol, ParsesTheClientsRequests) {
  auto m = parse_text(
      R"({"op":"subscribe","subscriptions":[{"id":0,"channelId":3},{"id":1,"channelId":5}]})");
  ASSERT_EQ(m.op, ClientMessage::Op::kSubscribe);
  ASSERT_EQ(m.subscriptions.size(), 2u);
  EXPECT_EQ(m.subscriptions[1], std::make_pair(1u, 5u));
  m = parse_text(R"({"op":"unsubscribe","subscriptionIds":[0,1]})");
  ASSERT_EQ(m.op, ClientMessage::Op::kUnsubscribe);
  EXPECT_EQ(m.ids, (std::vector<std::uint32_t>{0, 1}));
  m = parse_text(
      R"({"op":"advertise","channels":[{"id":2,"topic":"aero/select","encoding":"json","schemaName":"aero.Select"}]})");
  ASSERT_EQ(m.op, ClientMessage::Op::kAdvertise);
  EXPECT_EQ(m.channels.at(0).topic, "aero/select");
  m = parse_binary(std::string("\x01\x02\x00\x00\x00{}", 7));
  ASSERT_EQ(m.op, ClientMessage::Op::kPublish);
  EXPECT_EQ(m.channel_id, 2u);
  EXPECT_EQ(m.payload, "{}");
}

TEST(FoxgloveProtocol, RefusesWhatIsNotTheProtocol) {
  EXPECT_EQ(parse_text("not json").op, ClientMessage::Op::kInvalid);
  EXPECT_EQ(parse_text(R"({"subscriptions":[]})").op, ClientMessage::Op::kInvalid);
  EXPECT_EQ(parse_text(R"({"op":"subscribe","subscriptions":[{"id":-1,"channelId":3}]})").op,
            ClientMessage::Op::kInvalid);
  EXPECT_EQ(
      parse_text(R"({"op":"subscribe","subscriptions":[{"id":4294967296,"channelId":3}]})").op,
      ClientMessage::Op::kInvalid);
  EXPECT_EQ(parse_text(R"({"op":"getParameters","parameterNames":[]})").op,
            ClientMessage::Op::kOther);
  EXPECT_EQ(parse_binary(std::string("\x01\x02", 2)).op, ClientMessage::Op::kInvalid);
  EXPECT_EQ(parse_binary(std::string("\x02\x00\x00\x00\x00", 5)).op, ClientMessage::Op::kOther);
}

// The body frame's rotation is the measured pitch about y after the yaw about z: the front
// rotor (+x of the body) ends where the angles put it.
TEST(RigScene, TransformsPutTheFrontRotorWhereThePitchAndYawSay) {
  const double pitch = 0.3, yaw = -1.1;
  const json j = json::parse(frame_transforms(2'500'000'000, {pitch, yaw}, RigPose{0.1, 0.2}));
  ASSERT_EQ(j["transforms"].size(), 4u);
  const json& yaw_tf = j["transforms"][0];
  const json& body_tf = j["transforms"][1];
  EXPECT_EQ(yaw_tf["parent_frame_id"], "world");
  EXPECT_EQ(body_tf["parent_frame_id"], yaw_tf["child_frame_id"]);
  EXPECT_EQ(yaw_tf["timestamp"]["sec"], 2);
  EXPECT_EQ(yaw_tf["timestamp"]["nsec"], 500'000'000);
  // Rotate (1,0,0) by the body's then the yaw's quaternion.
  const auto rotate = [](const json& q, std::array<double, 3> v) {
    const double x = q["x"], y = q["y"], z = q["z"], w = q["w"];
    const std::array<double, 3> u{x, y, z};
    const auto cross = [](std::array<double, 3> a, std::array<double, 3> b) {
      return std::array<double, 3>{a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                                   a[0] * b[1] - a[1] * b[0]};
    };
    const auto t = cross(u, v);
    const auto t2 = std::array<double, 3>{2 * t[0], 2 * t[1], 2 * t[2]};
    const auto c = cross(u, t2);
    return std::array<double, 3>{v[0] + w * t2[0] + c[0], v[1] + w * t2[1] + c[1],
                                 v[2] + w * t2[2] + c[2]};
  };
  const auto front = rotate(yaw_tf["rotation"], rotate(body_tf["rotation"], {1, 0, 0}));
  EXPECT_NEAR(front[2], std::sin(pitch), 1e-12);  // lifted by the pitch
  EXPECT_NEAR(std::atan2(front[1], front[0]), yaw, 1e-12);
  EXPECT_EQ(j["transforms"][3]["child_frame_id"], "aero/ghost_body");
  EXPECT_EQ(json::parse(frame_transforms(0, {0, 0}, std::nullopt))["transforms"].size(), 2u);
}

TEST(RigScene, SceneHasTheBaseTheBodyAndTheGhostInTheirFrames) {
  const json j = json::parse(scene_update(0));
  ASSERT_EQ(j["entities"].size(), 3u);
  EXPECT_EQ(j["entities"][1]["frame_id"], "aero/body");
  EXPECT_EQ(j["entities"][1]["cylinders"].size(), 2u);  // the two rotors
  EXPECT_EQ(j["entities"][2]["frame_id"], "aero/ghost_body");
  EXPECT_LT(j["entities"][2]["cubes"][0]["color"]["a"].get<double>(), 1.0);
  // The schemas we advertise are JSON Schemas of objects, named as Foxglove's.
  EXPECT_EQ(json::parse(scene_update_schema())["title"], "foxglove.SceneUpdate");
  EXPECT_EQ(json::parse(frame_transforms_schema())["title"], "foxglove.FrameTransforms");
}

}  // namespace
}  // namespace aero::foxglove
