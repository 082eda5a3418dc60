#include "daemon/changes.h"

#include <algorithm>
#include <bit>
#include <cstring>
#include <map>

#include "core/common/error.h"
#include "core/mesh/ply.h"
#include "daemon/protocol.h"

namespace edgecarve {
namespace {

static_assert(std::endian::native == std::endian::little, "CHANGES payloads are little endian");

// One frozen chunk: its entries in the view (one in memory, or its tile
// pieces on disk).
struct FrozenGroup {
  std::string id;
  std::uint64_t first_version = 0;
  std::uint64_t vertices = 0;
  std::uint64_t triangles = 0;
  std::vector<const RetiredChunk*> parts;
};

std::uint64_t PayloadBytes(std::uint64_t vertices, std::uint64_t triangles) {
  return vertices * 12 + triangles * 12;
}

void AppendMesh(const TriangleMesh& mesh, std::uint32_t offset, std::string* vertices,
                std::string* triangles) {
  for (const Eigen::Vector3d& v : mesh.vertices) {
    const float xyz[3] = {static_cast<float>(v.x()), static_cast<float>(v.y()),
                          static_cast<float>(v.z())};
    vertices->append(reinterpret_cast<const char*>(xyz), sizeof xyz);
  }
  for (const auto& t : mesh.triangles) {
    const std::uint32_t abc[3] = {t[0] + offset, t[1] + offset, t[2] + offset};
    triangles->append(reinterpret_cast<const char*>(abc), sizeof abc);
  }
}

std::uint64_t ParseCount(const nlohmann::json& value, const char* name) {
  if (!value.is_number_integer() || value.get<std::int64_t>() < 0) {
    throw InputError("", std::string("CHANGES: \"") + name + "\" must be an integer >= 0");
  }
  return value.get<std::uint64_t>();
}

nlohmann::json PoseArray(const CameraPose& pose) {
  const Eigen::Quaterniond& q = pose.world_from_camera_rotation;
  return {pose.time_ns,
          pose.position_in_world.x(),
          pose.position_in_world.y(),
          pose.position_in_world.z(),
          q.x(),
          q.y(),
          q.z(),
          q.w()};
}

}  // namespace

std::string FrozenId(const RetiredChunk& chunk) {
  return "r" + std::to_string(chunk.run) + "-c" + std::to_string(chunk.index);
}

ChangesRequest ParseChangesRequest(const nlohmann::json& params, std::int64_t limit_bytes) {
  ChangesRequest request;
  request.max_bytes = limit_bytes;
  for (auto it = params.begin(); it != params.end(); ++it) {
    if (it.key() == "since") {
      request.since = ParseCount(*it, "since");
    } else if (it.key() == "max_bytes") {
      const std::uint64_t bytes = ParseCount(*it, "max_bytes");
      if (bytes == 0) throw InputError("", "CHANGES: \"max_bytes\" must be > 0");
      request.max_bytes = static_cast<std::int64_t>(
          std::min<std::uint64_t>(bytes, static_cast<std::uint64_t>(limit_bytes)));
    } else {
      throw InputError("", "CHANGES: unknown parameter '" + it.key() + "'");
    }
  }
  return request;
}

std::string EncodeChanges(const MapView& view, const ChangesRequest& request) {
  const bool reset = request.since > view.version;
  const std::uint64_t since = reset ? 0 : request.since;

  // Group the view's entries by chunk, in retirement order (first_version
  // never decreases along it).
  std::vector<FrozenGroup> groups;
  std::map<std::string, std::size_t> group_of;
  for (const auto& entry : view.retired) {
    if (entry->first_version <= since) continue;
    const std::string id = FrozenId(*entry);
    auto [it, added] = group_of.emplace(id, groups.size());
    if (added) {
      groups.push_back({id, entry->first_version, 0, 0, {}});
    }
    FrozenGroup& group = groups[it->second];
    group.first_version = std::min(group.first_version, entry->first_version);
    group.vertices += entry->vertices;
    group.triangles += entry->triangles;
    group.parts.push_back(entry.get());
  }
  std::stable_sort(groups.begin(), groups.end(), [](const FrozenGroup& a, const FrozenGroup& b) {
    return a.first_version < b.first_version;
  });

  // Whole versions while they fit (at least one), so that "version" is a
  // cursor the client can resume from.
  const auto budget = static_cast<std::uint64_t>(request.max_bytes);
  std::uint64_t covered = view.version;
  std::size_t taken = 0;
  std::uint64_t bytes = 0;
  while (taken < groups.size()) {
    std::size_t end = taken;
    std::uint64_t batch = 0;
    while (end < groups.size() && groups[end].first_version == groups[taken].first_version) {
      batch += PayloadBytes(groups[end].vertices, groups[end].triangles);
      ++end;
    }
    if (taken > 0 && bytes + batch > budget) {
      covered = groups[taken].first_version - 1;
      break;
    }
    bytes += batch;
    taken = end;
  }
  const bool complete = covered == view.version;
  const bool live_changed = complete && view.live_version > since;

  nlohmann::json frozen = nlohmann::json::array();
  std::string payload;
  for (std::size_t g = 0; g < taken; ++g) {
    const FrozenGroup& group = groups[g];
    std::string vertices, triangles;
    std::uint32_t offset = 0;
    for (const RetiredChunk* part : group.parts) {
      const std::shared_ptr<const TriangleMesh> mesh =
          part->mesh ? part->mesh : std::make_shared<const TriangleMesh>(ReadPlyFile(part->path));
      AppendMesh(*mesh, offset, &vertices, &triangles);
      offset += static_cast<std::uint32_t>(mesh->vertices.size());
    }
    frozen.push_back({{"id", group.id},
                      {"vertices", vertices.size() / 12},
                      {"triangles", triangles.size() / 12}});
    payload += vertices;
    payload += triangles;
  }

  nlohmann::json header = {{"class", "CHANGES"},    {"since", request.since},
                           {"version", covered},    {"complete", complete},
                           {"frames", view.frames}, {"time_ns", view.time_ns},
                           {"frame", view.frame},   {"frozen", frozen}};
  if (reset) header["reset"] = true;
  if (view.origin.valid) {
    header["origin"] = {view.origin.latitude_deg, view.origin.longitude_deg,
                        view.origin.altitude_m};
  }
  if (live_changed) {
    header["live"] = {{"version", view.live_version},
                      {"vertices", view.live->vertices.size()},
                      {"triangles", view.live->triangles.size()}};
    std::string vertices, triangles;
    AppendMesh(*view.live, 0, &vertices, &triangles);
    payload += vertices;
    payload += triangles;
  }
  if (view.has_camera) {
    const nlohmann::json pose = PoseArray(view.camera);
    header["camera"] = {{"time_ns", view.camera.time_ns},
                        {"position", {pose[1], pose[2], pose[3]}},
                        {"rotation_xyzw", {pose[4], pose[5], pose[6], pose[7]}}};
  }
  nlohmann::json poses = nlohmann::json::array();
  for (const auto& block : view.trajectory) {
    if (block->empty() || block->back().version <= since) continue;
    for (const CameraPose& pose : *block) {
      if (pose.version > since && pose.version <= covered) poses.push_back(PoseArray(pose));
    }
  }
  header["poses"] = std::move(poses);
  header["bytes"] = payload.size();
  return JsonLine(header) + payload;
}

}  // namespace edgecarve
