#include "tools/eval/distance.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace edgecarve::eval {
namespace {

constexpr std::uint32_t kLeafSize = 4;

Eigen::Vector3d ClosestPointOnSegment(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                      const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double length2 = ab.squaredNorm();
  if (length2 <= 0.0) return a;
  const double t = std::clamp((p - a).dot(ab) / length2, 0.0, 1.0);
  return a + t * ab;
}

}  // namespace

Eigen::Vector3d ClosestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                       const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  // Region tests on the barycentric parameters: the closest point is a
  // corner, a point of an edge, or the projection onto the plane.
  const Eigen::Vector3d ab = b - a;
  const Eigen::Vector3d ac = c - a;
  const double area2 = ab.cross(ac).squaredNorm();
  const double scale2 = std::max({ab.squaredNorm(), ac.squaredNorm(), (c - b).squaredNorm()});
  if (area2 <= 1e-24 * scale2 * scale2) {
    // Degenerate (collinear or coincident corners): the nearest of the edges.
    Eigen::Vector3d best = ClosestPointOnSegment(p, a, b);
    for (const Eigen::Vector3d& candidate :
         {ClosestPointOnSegment(p, b, c), ClosestPointOnSegment(p, c, a)}) {
      if ((candidate - p).squaredNorm() < (best - p).squaredNorm()) best = candidate;
    }
    return best;
  }
  const Eigen::Vector3d ap = p - a;
  const double d1 = ab.dot(ap);
  const double d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return a;

  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp);
  const double d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return b;

  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return a + ab * (d1 / (d1 - d3));

  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp);
  const double d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return c;

  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return a + ac * (d2 / (d2 - d6));

  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0) {
    return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  }
  const double inverse = 1.0 / (va + vb + vc);
  return a + ab * (vb * inverse) + ac * (vc * inverse);
}

void BoxTree::Build(const std::vector<Eigen::AlignedBox3d>& boxes) {
  nodes_.clear();
  order_.resize(boxes.size());
  if (boxes.empty()) return;
  std::vector<Eigen::Vector3d> centres(boxes.size());
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    order_[i] = static_cast<std::uint32_t>(i);
    centres[i] = boxes[i].center();
  }
  nodes_.reserve(2 * boxes.size() / kLeafSize + 2);
  nodes_.emplace_back();
  BuildNode(centres, 0, static_cast<std::uint32_t>(boxes.size()), boxes);
}

std::uint32_t BoxTree::BuildNode(std::vector<Eigen::Vector3d>& centres, std::uint32_t first,
                                 std::uint32_t count,
                                 const std::vector<Eigen::AlignedBox3d>& boxes) {
  // The caller has already appended this node; build it at the last slot.
  const auto self = static_cast<std::uint32_t>(nodes_.size() - 1);
  Eigen::AlignedBox3d box;
  Eigen::AlignedBox3d centre_box;
  for (std::uint32_t k = first; k < first + count; ++k) {
    box.extend(boxes[order_[k]]);
    centre_box.extend(centres[order_[k]]);
  }
  nodes_[self].box = box;
  if (count <= kLeafSize || centre_box.sizes().maxCoeff() <= 0.0) {
    nodes_[self].first = first;
    nodes_[self].count = count;
    return self;
  }
  int axis = 0;
  centre_box.sizes().maxCoeff(&axis);
  const std::uint32_t half = count / 2;
  std::nth_element(
      order_.begin() + first, order_.begin() + first + half, order_.begin() + first + count,
      [&](std::uint32_t x, std::uint32_t y) { return centres[x][axis] < centres[y][axis]; });
  const auto left = static_cast<std::uint32_t>(nodes_.size());
  nodes_.emplace_back();
  BuildNode(centres, first, half, boxes);
  const auto right = static_cast<std::uint32_t>(nodes_.size());
  nodes_.emplace_back();
  BuildNode(centres, first + half, count - half, boxes);
  nodes_[self].first = left;
  nodes_[self].right = right;
  nodes_[self].count = 0;
  return self;
}

NearestResult BoxTree::Nearest(const Eigen::Vector3d& p, const void* context, SquaredDistanceFn fn,
                               double max_distance) const {
  NearestResult result;
  result.distance = std::numeric_limits<double>::infinity();
  if (nodes_.empty()) return result;
  double best2 = std::isfinite(max_distance) ? max_distance * max_distance
                                             : std::numeric_limits<double>::infinity();
  bool found = false;
  std::uint32_t stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& node = nodes_[stack[--top]];
    if (node.box.squaredExteriorDistance(p) > best2) continue;
    if (node.count > 0) {
      for (std::uint32_t k = node.first; k < node.first + node.count; ++k) {
        Eigen::Vector3d closest;
        const double d2 = fn(context, order_[k], p, &closest);
        if (d2 <= best2) {
          best2 = d2;
          result.index = order_[k];
          result.closest = closest;
          found = true;
        }
      }
      continue;
    }
    const std::uint32_t left = node.first;
    const std::uint32_t right = node.right;
    const double dl = nodes_[left].box.squaredExteriorDistance(p);
    const double dr = nodes_[right].box.squaredExteriorDistance(p);
    // Push the farther child first so that the nearer one is searched first.
    if (dl <= dr) {
      if (dr <= best2) stack[top++] = right;
      if (dl <= best2) stack[top++] = left;
    } else {
      if (dl <= best2) stack[top++] = left;
      if (dr <= best2) stack[top++] = right;
    }
  }
  if (found) result.distance = std::sqrt(best2);
  return result;
}

namespace {

double TriangleSquaredDistance(const void* context, std::uint32_t i, const Eigen::Vector3d& p,
                               Eigen::Vector3d* closest) {
  const auto& mesh = *static_cast<const TriangleMesh*>(context);
  const auto& t = mesh.triangles[i];
  *closest =
      ClosestPointOnTriangle(p, mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]]);
  return (*closest - p).squaredNorm();
}

double PointSquaredDistance(const void* context, std::uint32_t i, const Eigen::Vector3d& p,
                            Eigen::Vector3d* closest) {
  const auto& points = *static_cast<const std::vector<Eigen::Vector3d>*>(context);
  *closest = points[i];
  return (points[i] - p).squaredNorm();
}

}  // namespace

TriangleDistance::TriangleDistance(const TriangleMesh& mesh) : mesh_(mesh) {
  std::vector<Eigen::AlignedBox3d> boxes;
  boxes.reserve(mesh.triangles.size());
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
    Eigen::AlignedBox3d box;
    for (const std::uint32_t v : mesh.triangles[i]) {
      if (v >= mesh.vertices.size()) {
        throw std::invalid_argument("triangle " + std::to_string(i) + " has vertex index " +
                                    std::to_string(v) + " out of range");
      }
      box.extend(mesh.vertices[v]);
    }
    boxes.push_back(box);
  }
  tree_.Build(boxes);
}

NearestResult TriangleDistance::Nearest(const Eigen::Vector3d& p, double max_distance) const {
  return tree_.Nearest(p, &mesh_, &TriangleSquaredDistance, max_distance);
}

PointDistance::PointDistance(const std::vector<Eigen::Vector3d>& points) : points_(points) {
  std::vector<Eigen::AlignedBox3d> boxes;
  boxes.reserve(points.size());
  for (const Eigen::Vector3d& p : points) boxes.emplace_back(p, p);
  tree_.Build(boxes);
}

NearestResult PointDistance::Nearest(const Eigen::Vector3d& p, double max_distance) const {
  return tree_.Nearest(p, &points_, &PointSquaredDistance, max_distance);
}

}  // namespace edgecarve::eval
