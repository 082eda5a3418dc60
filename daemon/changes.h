// ?CHANGES: what changed in the map since a view version, for clients that
// keep their own copy (edgecarve-foxglove): the frozen surface added since
// then, each chunk once with its id; the live part as a whole when it
// changed; the newest camera pose and the trajectory poses published since.
//
// Reply: a JSON header line {"class":"CHANGES","since":V,"version":W,
// "complete":bool,"frozen":[{"id","vertices","triangles"}...],"live":{...}
// (only when it changed),"camera":{...},"poses":[[t,x,y,z,qx,qy,qz,qw]...],
// "bytes":N,...} and N bytes of meshes: for each frozen entry in order, then
// the live part, its vertices (float32 x y z, little endian) then its
// triangles (uint32 v0 v1 v2, indices into that mesh's vertices).
//
// The reply is bounded by max_bytes: frozen surface is added one view
// version at a time (what one publication retired, always at least one) and
// "version" is the newest version fully covered; "complete" is false when
// the client must ask again from there (the live part is sent only with the
// complete reply). A `since` newer than the view (a restarted daemon) is
// answered from 0 with "reset":true.
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>

#include "daemon/map_view.h"

namespace edgecarve {

struct ChangesRequest {
  std::uint64_t since = 0;     // view version the client has; 0 = nothing
  std::int64_t max_bytes = 0;  // payload bound (bytes), > 0
};

// Parses the parameters of ?CHANGES={...}; throws InputError. `max_bytes`
// defaults to and is capped by `limit_bytes`.
ChangesRequest ParseChangesRequest(const nlohmann::json& params, std::int64_t limit_bytes);

// The header line (with its '\n') followed by the payload. Reads chunk files
// that are only on disk; throws InputError when one cannot be read.
std::string EncodeChanges(const MapView& view, const ChangesRequest& request);

// The id of a frozen chunk in CHANGES replies: "r<run>-c<chunk>".
std::string FrozenId(const RetiredChunk& chunk);

}  // namespace edgecarve
