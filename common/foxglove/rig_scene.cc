#include "rig_scene.h"

#include <cmath>
#include <nlohmann/json.hpp>

namespace aero::foxglove {
namespace {

using nlohmann::json;

json time_of(std::int64_t t_ns) {
  const std::int64_t t = std::max<std::int64_t>(t_ns, 0);
  return {{"sec", t / 1'000'000'000}, {"nsec", t % 1'000'000'000}};
}
json vec3(double x, double y, double z) { return {{"x", x}, {"y", y}, {"z", z}}; }
json quat_z(double a) {
  return {{"x", 0.0}, {"y", 0.0}, {"z", std::sin(a / 2)}, {"w", std::cos(a / 2)}};
}
// Pitch lifts +x: a rotation about y by −pitch (the right-hand rule turns +x down).
json quat_pitch(double p) {
  return {{"x", 0.0}, {"y", std::sin(-p / 2)}, {"z", 0.0}, {"w", std::cos(-p / 2)}};
}
json identity() { return {{"x", 0.0}, {"y", 0.0}, {"z", 0.0}, {"w", 1.0}}; }
// The rotor discs: the front (pitch) rotor's thrust along z, the back (yaw) rotor's along y.
json quat_disc_along_y() {
  return {{"x", std::sin(M_PI / 4)}, {"y", 0.0}, {"z", 0.0}, {"w", std::cos(M_PI / 4)}};
}

json transform(std::int64_t t_ns, const char* parent, const char* child, json translation,
               json rotation) {
  return {{"timestamp", time_of(t_ns)},
          {"parent_frame_id", parent},
          {"child_frame_id", child},
          {"translation", std::move(translation)},
          {"rotation", std::move(rotation)}};
}

json color(double r, double g, double b, double a) {
  return {{"r", r}, {"g", g}, {"b", b}, {"a", a}};
}
json pose(json position, json orientation) {
  return {{"position", std::move(position)}, {"orientation", std::move(orientation)}};
}
json cylinder(json p, json size, json c) {
  return {{"pose", std::move(p)},
          {"size", std::move(size)},
          {"bottom_scale", 1.0},
          {"top_scale", 1.0},
          {"color", std::move(c)}};
}
json cube(json p, json size, json c) {
  return {{"pose", std::move(p)}, {"size", std::move(size)}, {"color", std::move(c)}};
}

json entity(std::int64_t t_ns, const char* frame, const char* id, json cubes, json cylinders) {
  return {{"timestamp", time_of(t_ns)},
          {"frame_id", frame},
          {"id", id},
          {"lifetime", {{"sec", 0}, {"nsec", 0}}},
          {"frame_locked", true},
          {"metadata", json::array()},
          {"arrows", json::array()},
          {"cubes", std::move(cubes)},
          {"spheres", json::array()},
          {"cylinders", std::move(cylinders)},
          {"lines", json::array()},
          {"triangles", json::array()},
          {"texts", json::array()},
          {"models", json::array()}};
}

// The beam and its two rotors in `frame`, in `alpha`.
json body(std::int64_t t_ns, const char* frame, const char* id, double alpha) {
  const json beam = cube(pose(vec3(0, 0, 0), identity()), vec3(2 * kArm_m, 0.03, 0.03),
                         color(0.75, 0.75, 0.8, alpha));
  const json front = cylinder(pose(vec3(kArm_m, 0, 0), identity()), vec3(0.13, 0.13, 0.02),
                              color(0.9, 0.3, 0.2, alpha));
  const json back = cylinder(pose(vec3(-kArm_m, 0, 0), quat_disc_along_y()), vec3(0.13, 0.13, 0.02),
                             color(0.2, 0.4, 0.9, alpha));
  return entity(t_ns, frame, id, json::array({beam}), json::array({front, back}));
}

// A JSON Schema object of the given properties, all required.
json object_schema(const char* title, json properties) {
  json required = json::array();
  for (auto it = properties.begin(); it != properties.end(); ++it) required.push_back(it.key());
  json j = {{"type", "object"}, {"properties", std::move(properties)}, {"required", required}};
  if (title != nullptr) j["title"] = title;
  return j;
}
json number() { return {{"type", "number"}}; }
json text() { return {{"type", "string"}}; }
json array_of(json items) { return {{"type", "array"}, {"items", std::move(items)}}; }
json time_schema() {
  return object_schema("time",
                       {{"sec", {{"type", "integer"}, {"minimum", 0}}},
                        {"nsec", {{"type", "integer"}, {"minimum", 0}, {"maximum", 999999999}}}});
}
json vec3_schema() {
  return object_schema("foxglove.Vector3", {{"x", number()}, {"y", number()}, {"z", number()}});
}
json quat_schema() {
  return object_schema("foxglove.Quaternion",
                       {{"x", number()}, {"y", number()}, {"z", number()}, {"w", number()}});
}
json pose_schema() {
  return object_schema("foxglove.Pose",
                       {{"position", vec3_schema()}, {"orientation", quat_schema()}});
}
json color_schema() {
  return object_schema("foxglove.Color",
                       {{"r", number()}, {"g", number()}, {"b", number()}, {"a", number()}});
}

}  // namespace

std::string frame_transforms(std::int64_t t_ns, const RigPose& measured,
                             const std::optional<RigPose>& ghost) {
  json list = json::array();
  const auto pair = [&](const char* yaw_frame, const char* body_frame, const RigPose& p) {
    list.push_back(
        transform(t_ns, "world", yaw_frame, vec3(0, 0, kPivotHeight_m), quat_z(p.yaw_rad)));
    list.push_back(transform(t_ns, yaw_frame, body_frame, vec3(0, 0, 0), quat_pitch(p.pitch_rad)));
  };
  pair("aero/yaw", "aero/body", measured);
  if (ghost) pair("aero/ghost_yaw", "aero/ghost_body", *ghost);
  return json{{"transforms", list}}.dump();
}

std::string rig_angles(std::int64_t t_ns, const RigPose& measured,
                       const std::optional<RigPose>& reference) {
  constexpr double kDeg = 180.0 / M_PI;
  const auto deg = [&](double rad) {
    return std::isfinite(rad) ? json(rad * kDeg) : json(nullptr);
  };
  return json{{"timestamp", time_of(t_ns)},
              {"pitch_deg", deg(measured.pitch_rad)},
              {"yaw_deg", deg(measured.yaw_rad)},
              {"pitch_ref_deg", reference ? deg(reference->pitch_rad) : json(nullptr)},
              {"yaw_ref_deg", reference ? deg(reference->yaw_rad) : json(nullptr)}}
      .dump();
}

std::string scene_update(std::int64_t t_ns) {
  const json post = cylinder(pose(vec3(0, 0, kPivotHeight_m / 2), identity()),
                             vec3(0.04, 0.04, kPivotHeight_m), color(0.3, 0.3, 0.3, 1.0));
  const json foot =
      cube(pose(vec3(0, 0, 0.01), identity()), vec3(0.25, 0.25, 0.02), color(0.2, 0.2, 0.2, 1.0));
  const json base = entity(t_ns, "world", "base", json::array({foot}), json::array({post}));
  return json{{"deletions", json::array()},
              {"entities", json::array({base, body(t_ns, "aero/body", "body", 1.0),
                                        body(t_ns, "aero/ghost_body", "ghost", 0.25)})}}
      .dump();
}

const std::string& frame_transforms_schema() {
  static const std::string s =
      object_schema("foxglove.FrameTransforms",
                    {{"transforms", array_of(object_schema("foxglove.FrameTransform",
                                                           {{"timestamp", time_schema()},
                                                            {"parent_frame_id", text()},
                                                            {"child_frame_id", text()},
                                                            {"translation", vec3_schema()},
                                                            {"rotation", quat_schema()}}))}})
          .dump();
  return s;
}

const std::string& scene_update_schema() {
  static const std::string s = [] {
    const json cube_s = object_schema(
        "foxglove.CubePrimitive",
        {{"pose", pose_schema()}, {"size", vec3_schema()}, {"color", color_schema()}});
    const json cylinder_s =
        object_schema("foxglove.CylinderPrimitive", {{"pose", pose_schema()},
                                                     {"size", vec3_schema()},
                                                     {"bottom_scale", number()},
                                                     {"top_scale", number()},
                                                     {"color", color_schema()}});
    const json any_array = {{"type", "array"}};
    const json entity_s = object_schema(
        "foxglove.SceneEntity",
        {{"timestamp", time_schema()},
         {"frame_id", text()},
         {"id", text()},
         {"lifetime", object_schema("duration", {{"sec", {{"type", "integer"}}},
                                                 {"nsec", {{"type", "integer"}, {"minimum", 0}}}})},
         {"frame_locked", {{"type", "boolean"}}},
         {"metadata", any_array},
         {"arrows", any_array},
         {"cubes", array_of(cube_s)},
         {"spheres", any_array},
         {"cylinders", array_of(cylinder_s)},
         {"lines", any_array},
         {"triangles", any_array},
         {"texts", any_array},
         {"models", any_array}});
    return object_schema("foxglove.SceneUpdate",
                         {{"deletions", any_array}, {"entities", array_of(entity_s)}})
        .dump();
  }();
  return s;
}

const std::string& rig_angles_schema() {
  static const std::string s = [] {
    const json angle = {{"type", json::array({"number", "null"})}};
    return object_schema("aero.RigAngles", {{"timestamp", time_schema()},
                                            {"pitch_deg", angle},
                                            {"yaw_deg", angle},
                                            {"pitch_ref_deg", angle},
                                            {"yaw_ref_deg", angle}})
        .dump();
  }();
  return s;
}

}  // namespace aero::foxglove
