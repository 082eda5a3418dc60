#include "daemon/pipeline.h"

#include <algorithm>

#include "core/common/error.h"
#include "core/common/log.h"

namespace edgecarve {

EdgecarvePipeline::EdgecarvePipeline(const FrontendOptions& frontend_options,
                                     const CarverOptions& carver_options,
                                     const PinholeIntrinsics& intrinsics, RetiredSurfaceSink* sink)
    : frontend_(frontend_options, intrinsics), carver_(carver_options, sink) {}

bool EdgecarvePipeline::RunBackend() {
  MapUpdate update = std::move(pending_.front());
  pending_.pop_front();
  if (keep_points_) {
    if (accepted_points_.scalars.empty()) accepted_points_.scalars.push_back({"reprojection_error_px", {}});
    auto& errors = accepted_points_.scalars.front().second;
    for (const MapPoint& point : update.points) {
      accepted_points_.points.push_back(point.point_in_world);
      errors.push_back(point.mean_reprojection_error_px);
    }
  }
  try {
    last_stats_ = carver_.Update(update);
  } catch (const InputError& e) {
    ++backend_failures_;
    EC_LOG(kWarning, "core") << "back-end rejected an update: " << e.what();
    return false;
  }
  mesh_dirty_ = true;
  return true;
}

FrameWork EdgecarvePipeline::ProcessFrame(const Frame& frame, const Rigid3d& world_from_camera,
                                          DurationNs budget_ns, int degrade_level) {
  FrameWork work;
  const TimestampNs start = MonotonicNowNs();
  DurationNs frontend_budget = 0;
  if (budget_ns > 0) {
    const double share = std::max(0.4, 1.0 - 0.15 * degrade_level);
    frontend_budget = static_cast<DurationNs>(static_cast<double>(budget_ns) * share);
  }
  FrontendResult result = frontend_.ProcessFrame(frame, world_from_camera, frontend_budget);
  const TimestampNs frontend_end = MonotonicNowNs();
  work.frontend_ns = frontend_end - start;
  if (result.update) {
    work.keyframe = true;
    work.new_points = result.update->points.size();
    pending_.push_back(std::move(*result.update));
  }
  const std::size_t may_defer = budget_ns > 0 ? static_cast<std::size_t>(degrade_level) : 0;
  while (!pending_.empty()) {
    const bool over = budget_ns > 0 && MonotonicNowNs() - start >= budget_ns;
    if (over && pending_.size() <= may_defer) break;  // a later frame takes it
    RunBackend();
  }
  work.backend_ns = MonotonicNowNs() - frontend_end;
  work.deferred_updates = pending_.size();
  return work;
}

void EdgecarvePipeline::Finish() {
  MapUpdate rest = frontend_.Finish();
  if (!rest.cameras.empty() || !rest.points.empty()) pending_.push_back(std::move(rest));
  while (!pending_.empty()) RunBackend();
}

std::shared_ptr<const TriangleMesh> EdgecarvePipeline::LiveMesh() {
  if (mesh_dirty_ || !mesh_cache_) {
    auto mesh = std::make_shared<TriangleMesh>();
    carver_.ExtractLiveMesh(mesh.get());
    mesh_cache_ = std::move(mesh);
    mesh_dirty_ = false;
  }
  return mesh_cache_;
}

MapCounts EdgecarvePipeline::Counts() const {
  MapCounts counts;
  counts.points = last_stats_.vertices;
  counts.cells = last_stats_.cells;
  counts.live_triangles = mesh_cache_ ? mesh_cache_->triangles.size() : 0;
  counts.active_tracks = static_cast<std::uint64_t>(frontend_.ActiveTracks());
  counts.points_total = static_cast<std::uint64_t>(frontend_.Totals().accepted);
  return counts;
}

}  // namespace edgecarve

#include "daemon/chunk_store.h"

namespace edgecarve {

void ChunkStoreSink::Append(const TriangleMesh& frozen_chunk) { store_->Append(frozen_chunk); }

}  // namespace edgecarve
