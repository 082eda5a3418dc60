#include "tools/foxglove/scene_encoding.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/descriptor.pb.h>
#include <websocketpp/base64/base64.hpp>

#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>

#include "foxglove/schemas.pb.h"

namespace edgecarve::foxglove {
namespace {

void SetTime(TimestampNs time_ns, google::protobuf::Timestamp* out) {
  const TimestampNs t = std::max<TimestampNs>(time_ns, 0);
  out->set_seconds(t / kNanosPerSecond);
  out->set_nanos(static_cast<int>(t % kNanosPerSecond));
}

void SetColor(double r, double g, double b, ::foxglove::Color* out) {
  out->set_r(r);
  out->set_g(g);
  out->set_b(b);
  out->set_a(1.0);
}

// A blue -> cyan -> green -> yellow -> red ramp over [0, 1].
void Ramp(double s, ::foxglove::Color* out) {
  s = std::clamp(s, 0.0, 1.0);
  const double r = std::clamp(1.5 - std::abs(4 * s - 3), 0.0, 1.0);
  const double g = std::clamp(1.5 - std::abs(4 * s - 2), 0.0, 1.0);
  const double b = std::clamp(1.5 - std::abs(4 * s - 1), 0.0, 1.0);
  SetColor(r, g, b, out);
}

void AddPoint(const std::array<float, 3>& v, ::foxglove::TriangleListPrimitive* list) {
  ::foxglove::Point3* p = list->add_points();
  p->set_x(v[0]);
  p->set_y(v[1]);
  p->set_z(v[2]);
}

void FillTriangles(const ChangedMesh& mesh, const MeshStyle& style,
                   ::foxglove::TriangleListPrimitive* list) {
  list->mutable_pose()->mutable_orientation()->set_w(1.0);
  const double span = style.height_max_m - style.height_min_m;
  if (style.color == MeshColor::kHeight) {
    // Indexed: each vertex once, coloured by its height.
    for (const auto& v : mesh.vertices) {
      AddPoint(v, list);
      const double height = style.height_is_minus_y ? -v[1] : v[2];
      Ramp((height - style.height_min_m) / span, list->add_colors());
    }
    for (const auto& t : mesh.triangles) {
      for (const std::uint32_t i : t) list->add_indices(i);
    }
    return;
  }
  // Flat shading by the face normal: three points per triangle, no indices
  // (Foxglove reads consecutive triples then).
  for (const auto& t : mesh.triangles) {
    const auto& a = mesh.vertices[t[0]];
    const auto& b = mesh.vertices[t[1]];
    const auto& c = mesh.vertices[t[2]];
    const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const double w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    double n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
    const double length = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (double& x : n) x = length > 0 ? x / length : 0.0;
    for (const auto* v : {&a, &b, &c}) {
      AddPoint(*v, list);
      SetColor(0.5 + 0.5 * n[0], 0.5 + 0.5 * n[1], 0.5 + 0.5 * n[2], list->add_colors());
    }
  }
}

void CollectFiles(const google::protobuf::FileDescriptor* file,
                  std::set<const google::protobuf::FileDescriptor*>* seen,
                  google::protobuf::FileDescriptorSet* set) {
  if (!seen->insert(file).second) return;
  for (int i = 0; i < file->dependency_count(); ++i) CollectFiles(file->dependency(i), seen, set);
  file->CopyTo(set->add_file());  // dependencies first, as descriptor pools want them
}

std::string Serialize(const google::protobuf::MessageLite& message) {
  std::string bytes;
  message.SerializeToString(&bytes);
  return bytes;
}

}  // namespace

std::string EncodeSceneUpdate(const std::vector<const ChangedMesh*>& meshes, TimestampNs time_ns,
                              std::uint64_t map_version, const MeshStyle& style, bool delete_all) {
  ::foxglove::SceneUpdate update;
  if (delete_all) {
    ::foxglove::SceneEntityDeletion* deletion = update.add_deletions();
    SetTime(time_ns, deletion->mutable_timestamp());
    deletion->set_type(::foxglove::SceneEntityDeletion::ALL);
  }
  for (const ChangedMesh* mesh : meshes) {
    ::foxglove::SceneEntity* entity = update.add_entities();
    SetTime(time_ns, entity->mutable_timestamp());
    entity->set_frame_id(kWorldFrame);
    entity->set_id(mesh->id);
    entity->set_frame_locked(true);
    ::foxglove::KeyValuePair* version = entity->add_metadata();
    version->set_key("map_version");
    version->set_value(std::to_string(map_version));
    ::foxglove::KeyValuePair* triangles = entity->add_metadata();
    triangles->set_key("triangles");
    triangles->set_value(std::to_string(mesh->triangles.size()));
    FillTriangles(*mesh, style, entity->add_triangles());
  }
  return Serialize(update);
}

std::string EncodeFrameTransform(const ReplyPose& pose) {
  ::foxglove::FrameTransform transform;
  SetTime(pose.time_ns, transform.mutable_timestamp());
  transform.set_parent_frame_id(kWorldFrame);
  transform.set_child_frame_id(kCameraFrame);
  transform.mutable_translation()->set_x(pose.position[0]);
  transform.mutable_translation()->set_y(pose.position[1]);
  transform.mutable_translation()->set_z(pose.position[2]);
  transform.mutable_rotation()->set_x(pose.rotation_xyzw[0]);
  transform.mutable_rotation()->set_y(pose.rotation_xyzw[1]);
  transform.mutable_rotation()->set_z(pose.rotation_xyzw[2]);
  transform.mutable_rotation()->set_w(pose.rotation_xyzw[3]);
  return Serialize(transform);
}

std::string EncodePosesInFrame(const std::vector<ReplyPose>& poses, TimestampNs time_ns) {
  ::foxglove::PosesInFrame message;
  SetTime(time_ns, message.mutable_timestamp());
  message.set_frame_id(kWorldFrame);
  for (const ReplyPose& pose : poses) {
    ::foxglove::Pose* p = message.add_poses();
    p->mutable_position()->set_x(pose.position[0]);
    p->mutable_position()->set_y(pose.position[1]);
    p->mutable_position()->set_z(pose.position[2]);
    p->mutable_orientation()->set_x(pose.rotation_xyzw[0]);
    p->mutable_orientation()->set_y(pose.rotation_xyzw[1]);
    p->mutable_orientation()->set_z(pose.rotation_xyzw[2]);
    p->mutable_orientation()->set_w(pose.rotation_xyzw[3]);
  }
  return Serialize(message);
}

std::string EncodeCompressedImage(TimestampNs time_ns, const std::string& jpeg) {
  ::foxglove::CompressedImage image;
  SetTime(time_ns, image.mutable_timestamp());
  image.set_frame_id(kCameraFrame);
  image.set_data(jpeg);
  image.set_format("jpeg");
  return Serialize(image);
}

std::string EncodeLog(TimestampNs time_ns, int level, const std::string& name,
                      const std::string& message) {
  ::foxglove::Log log;
  SetTime(time_ns, log.mutable_timestamp());
  log.set_level(static_cast<::foxglove::Log::Level>(std::clamp(level, 0, 5)));
  log.set_name(name);
  log.set_message(message);
  return Serialize(log);
}

std::string SchemaBase64(const std::string& message_name) {
  const google::protobuf::Descriptor* descriptor =
      google::protobuf::DescriptorPool::generated_pool()->FindMessageTypeByName(message_name);
  if (descriptor == nullptr) throw std::invalid_argument("no schema " + message_name);
  google::protobuf::FileDescriptorSet set;
  std::set<const google::protobuf::FileDescriptor*> seen;
  CollectFiles(descriptor->file(), &seen, &set);
  return Base64(Serialize(set));
}

std::string Base64(const std::string& bytes) { return websocketpp::base64_encode(bytes); }

}  // namespace edgecarve::foxglove
