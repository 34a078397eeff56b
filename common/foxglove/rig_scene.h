#pragma once
// The AERO in Foxglove's 3D panel, as Foxglove's well-known schemas in JSON
// (foxglove.FrameTransforms, foxglove.SceneUpdate; their fields as @foxglove/schemas defines
// them; docs/DESIGN.md, "Foxglove, live", says why JSON).
//
// Frames (z up, metres): "world" → "aero/yaw" (the pivot, kPivotHeight_m above the base,
// turned by the yaw about z) → "aero/body" (the beam, turned by the pitch about the pivot's y
// axis: a positive pitch lifts the front rotor, +x). The ghost is the same pair of frames at
// the set point: "aero/ghost_yaw" → "aero/ghost_body". The scene: the base post in "world";
// the beam and its two rotors in "aero/body"; the same, translucent, in "aero/ghost_body".
// The same poses as plain angles go out as aero.RigAngles (our own JSON Schema). Each entity is
// frame-locked, so the scene is sent once (and again for late clients) and the
// transforms move it.
#include <cstdint>
#include <optional>
#include <string>

namespace aero::foxglove {

// The rotors sit at ±kArm_m along the beam: the thrust's moment arm D (Quanser documents
// 0.158 m; the nonlinear model's arm_m).
inline constexpr double kArm_m = 0.158;
inline constexpr double kPivotHeight_m = 0.35;

struct RigPose {
  double pitch_rad = 0, yaw_rad = 0;
};

// foxglove.FrameTransforms at plant time t_ns: the measured pose, and the ghost's when given.
std::string frame_transforms(std::int64_t t_ns, const RigPose& measured,
                             const std::optional<RigPose>& ghost);
// aero.RigAngles: the measured pitch and yaw and the set point's, in degrees, for plots of the
// angles against the command (null: no set point yet).
std::string rig_angles(std::int64_t t_ns, const RigPose& measured,
                       const std::optional<RigPose>& reference);
// foxglove.SceneUpdate: the base, the body and the ghost.
std::string scene_update(std::int64_t t_ns);

// JSON Schemas of the two messages (the fields we send, as Foxglove's own schemas name and type
// them), for the channels' advertisement.
const std::string& frame_transforms_schema();
const std::string& scene_update_schema();
const std::string& rig_angles_schema();

}  // namespace aero::foxglove
