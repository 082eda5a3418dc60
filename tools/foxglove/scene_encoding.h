// Foxglove protobuf messages built from what ?CHANGES returns: the mesh as
// foxglove.SceneUpdate (one entity per frozen chunk, "live" for the live
// part), the camera as foxglove.FrameTransform, the trajectory as
// foxglove.PosesInFrame, log lines as foxglove.Log; and the schemas as the
// base64 FileDescriptorSet the WebSocket protocol advertises.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/common/time.h"
#include "tools/ctl/changes_reply.h"
#include "tools/foxglove/bridge_options.h"

namespace edgecarve::foxglove {

inline constexpr const char* kWorldFrame = "world";
inline constexpr const char* kCameraFrame = "camera";
inline constexpr const char* kLiveEntity = "live";

struct MeshStyle {
  MeshColor color = MeshColor::kHeight;
  double height_min_m = -3.0;
  double height_max_m = 12.0;
  bool height_is_minus_y = false;  // kitti_odometry frame: y points down
};

// One SceneUpdate holding `meshes` as entities (id = mesh id, one
// TriangleListPrimitive each, frame "world", metadata map_version), after
// deleting every entity first when `delete_all` (a new session).
std::string EncodeSceneUpdate(const std::vector<const ChangedMesh*>& meshes, TimestampNs time_ns,
                              std::uint64_t map_version, const MeshStyle& style, bool delete_all);

// world -> camera at the pose's time.
std::string EncodeFrameTransform(const ReplyPose& pose);
std::string EncodePosesInFrame(const std::vector<ReplyPose>& poses, TimestampNs time_ns);
// A JPEG in the camera frame.
std::string EncodeCompressedImage(TimestampNs time_ns, const std::string& jpeg);
// level: 1 debug .. 5 fatal (foxglove.Log.Level).
std::string EncodeLog(TimestampNs time_ns, int level, const std::string& name,
                      const std::string& message);

// The base64 FileDescriptorSet of the schema file (with its imports) for a
// message name such as "foxglove.SceneUpdate"; throws std::invalid_argument
// for a name the schema file does not define.
std::string SchemaBase64(const std::string& message_name);

std::string Base64(const std::string& bytes);

}  // namespace edgecarve::foxglove
