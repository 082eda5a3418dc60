// KITTI raw timestamps.txt: one "YYYY-MM-DD hh:mm:ss.nnnnnnnnn" per line.
#pragma once

#include <filesystem>
#include <vector>

#include "core/common/time.h"

namespace edgecarve {

// Throws InputError naming file:line for a malformed line or a timestamp
// earlier than the one before it.
std::vector<TimestampNs> ReadTimestampsFile(const std::filesystem::path& path);

// Writes the same format (used by the generator and tests).
void WriteTimestampsFile(const std::filesystem::path& path, const std::vector<TimestampNs>& times);

}  // namespace edgecarve
