// What edgecarve-eval shows: the summary, one JSON line, the ground-truth
// points coloured by error, and a top-down error map.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/mesh/ply.h"
#include "tools/eval/free_space.h"
#include "tools/eval/ground_truth.h"
#include "tools/eval/metrics.h"
#include "tools/eval/movers.h"

namespace edgecarve::eval {

// What the run was about, for the reports.
struct RunInfo {
  std::string drive;
  std::string mesh;
  std::string gt_mesh;  // empty for Velodyne ground truth
  std::size_t first_frame = 0;
  std::size_t last_frame = 0;  // exclusive
  double voxel_m = 0.0;
  double max_range_m = 0.0;
  std::size_t gt_raw_points = 0;
  double seconds = 0.0;  // wall time of the evaluation
  std::vector<std::string> notes;
};

// With `free_space` given, its figures too (JSON key "free_space", null
// without).
std::string SummaryText(const RunInfo& info, const GroundTruth& gt, const EvalResult& result,
                        const FreeSpaceReport* free_space = nullptr,
                        const MoversReport* movers = nullptr);
// One line of JSON, no trailing newline.
std::string JsonLine(const RunInfo& info, const GroundTruth& gt, const EvalResult& result,
                     const FreeSpaceReport* free_space = nullptr,
                     const MoversReport* movers = nullptr);

// Error colour: 0 m dark blue through green and yellow to red at
// `color_max_m` and above (OpenCV's turbo map), as red, green, blue.
std::array<std::uint8_t, 3> ErrorColor(double error_m, double color_max_m);

// Ground-truth points with "property float error_m" and the error colour.
// Throws InputError when the file cannot be written.
void WriteErrorCloud(const GroundTruth& gt, const std::vector<double>& errors, double color_max_m,
                     const PlyMetadata& metadata, const std::filesystem::path& path);

// Top-down (x east right, y north up) map of the ground-truth points
// coloured by error (the largest error of a pixel wins, so that faults stay
// visible), the camera path in white, and a colour bar. Throws InputError
// when the PNG cannot be written.
void WriteTopDownErrorMap(const GroundTruth& gt, const std::vector<double>& errors,
                          double color_max_m, double metres_per_pixel,
                          const std::filesystem::path& path);

}  // namespace edgecarve::eval
