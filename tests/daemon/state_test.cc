// The state directory: journal (torn tails), tiles, resume and freezing of
// an earlier run's live surface, never deleting, the disk budget, export.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "core/mesh/mesh_topology.h"
#include "core/mesh/ply.h"
#include "daemon/chunk_store.h"
#include "daemon/map_storage.h"
#include "daemon/snapshot_writer.h"
#include "daemon/state/journal.h"
#include "daemon/state/map_state.h"
#include "tests/common/test_meshes.h"
#include "tests/common/test_support.h"

namespace edgecarve {
namespace {

using testing::Tetrahedron;
namespace fs = std::filesystem;

MapInfo Wanted() {
  MapInfo wanted;
  wanted.origin = GeoOrigin{48.1, 11.5, 519.0, true};
  return wanted;
}

std::unique_ptr<MapStorage> Open(const fs::path& dir, bool resume, MapOptions options = {}) {
  if (options.min_free_mb == MapOptions{}.min_free_mb) options.min_free_mb = 0;
  return MapStorage::Open(dir, options, Wanted(), resume, /*adopt_origin=*/false, "test");
}

std::shared_ptr<const MapView> LiveView(const TriangleMesh& live, std::uint64_t version) {
  auto view = std::make_shared<MapView>();
  view->live = std::make_shared<const TriangleMesh>(live);
  view->origin = Wanted().origin;
  view->version = version;
  return view;
}

TriangleMesh Export(const fs::path& dir, std::uint64_t map = 0,
                    std::optional<std::uint64_t> run = std::nullopt,
                    ExportSummary* summary = nullptr) {
  std::ostringstream out;
  const ExportSummary s = ExportMap(dir, map, run, out);
  if (summary != nullptr) *summary = s;
  std::istringstream in(out.str());
  return ReadPly(in, "export");
}

// A mesh of two tetrahedra (8 triangles): tetra at `a` and at `b`.
TriangleMesh Two(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  TriangleMesh mesh = Tetrahedron(a);
  const TriangleMesh other = Tetrahedron(b);
  const auto base = static_cast<std::uint32_t>(mesh.vertices.size());
  for (const auto& v : other.vertices) mesh.vertices.push_back(v);
  for (const auto& t : other.triangles)
    mesh.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
  return mesh;
}

TEST(JournalTest, TornTailIsIgnoredKeptAndCutBeforeTheNextAppend) {
  testing::TempDir dir;
  {
    StateJournal journal(dir.path());
    journal.Append({{{"type", "a"}}, {{"type", "b"}}});
  }
  {
    std::ofstream out(dir / "journal", std::ios::app | std::ios::binary);
    out << JournalLine({{"type", "c"}}).substr(0, 10);  // power cut inside an append
  }
  JournalContents contents = ReadJournal(dir.path());
  ASSERT_EQ(contents.records.size(), 2U);
  EXPECT_EQ(contents.bad_records, 1U);
  {
    StateJournal journal(dir.path());
    journal.Append({{{"type", "d"}}});
  }
  contents = ReadJournal(dir.path());
  ASSERT_EQ(contents.records.size(), 3U);
  EXPECT_EQ(contents.records[2]["type"], "d");
  EXPECT_EQ(contents.bad_records, 0U);
  bool kept = false;
  for (const auto& e : fs::directory_iterator(dir.path())) {
    kept |= e.path().filename().string().rfind("journal.torn-", 0) == 0;
  }
  EXPECT_TRUE(kept) << "the torn bytes are copied aside, not dropped";
  // A flipped byte in a middle record ends the consistent prefix there.
  std::ifstream in(dir / "journal", std::ios::binary);
  std::string data((std::istreambuf_iterator<char>(in)), {});
  data[3] ^= 1;
  std::ofstream(dir / "journal", std::ios::binary | std::ios::trunc) << data;
  EXPECT_EQ(ReadJournal(dir.path()).records.size(), 0U);
}

TEST(TileTest, TrianglesGoToTheTileOfTheirCentroid) {
  MapInfo map;
  map.tile_m = 100.0;
  const auto parts = SplitByTile(Two({10, 10, 0}, {-150, 250, 3}), map);
  ASSERT_EQ(parts.size(), 2U);
  EXPECT_EQ(parts.begin()->first, (TileKey{-2, 2}));
  EXPECT_EQ(parts.rbegin()->first, (TileKey{0, 0}));
  EXPECT_EQ(parts.begin()->second.triangles.size(), 4U);
  map.frame = "kitti_odometry";  // y is up: tiles over x and z
  EXPECT_EQ(TileOf({50, -500, 250}, map), (TileKey{0, 2}));
}

// Run 1 stores a chunk and a live snapshot, then dies (no final snapshot).
// Run 2 resumes: run 1's live surface becomes frozen, without the triangles
// of the chunk retired after the snapshot; nothing is duplicated or lost.
TEST(ResumeTest, ALaterRunFreezesTheLiveSurfaceOfAKilledRun) {
  testing::TempDir dir;
  const TriangleMesh live = Two({0, 0, 0}, {30, 0, 0});
  {
    auto storage = Open(dir.path(), false);
    ChunkStore chunks(storage.get());
    chunks.Append(Tetrahedron({250, 0, 0}));
    std::shared_ptr<const MapView> view = LiveView(live, 1);
    SnapshotOptions options;
    options.period_s = 0;
    SnapshotWriter writer(dir.path(), options, &chunks, [&] { return view; });
    ASSERT_TRUE(writer.WriteNow().has_value());
    // After the snapshot the tetrahedron at x = 30 retires: it is in the
    // chunk and still in the last live snapshot.
    chunks.Append(Tetrahedron({30, 0, 0}));
    EXPECT_EQ(chunks.WritePending(), 1);
  }  // killed: no final snapshot
  ExportSummary summary;
  TriangleMesh exported = Export(dir.path(), 0, std::nullopt, &summary);
  EXPECT_EQ(exported.triangles.size(), 12U) << "3 tetrahedra, the shared one once";
  EXPECT_EQ(summary.live_snapshots, 1U);

  auto storage = Open(dir.path(), true);
  EXPECT_TRUE(storage->Resumed());
  EXPECT_EQ(storage->Run(), 2U);
  EXPECT_EQ(storage->FirstChunk(), 2U);  // chunk 1 of run 2 holds run 1's live surface
  EXPECT_EQ(storage->FrozenTriangles(), 12U);
  ChunkStore chunks(storage.get());
  EXPECT_EQ(chunks.Chunks().size(), 3U);  // two pieces of run 1, one frozen piece
  chunks.Append(Tetrahedron({500, 0, 0}));
  EXPECT_EQ(chunks.WritePending(), 1);
  exported = Export(dir.path(), 0, std::nullopt, &summary);
  EXPECT_EQ(exported.triangles.size(), 16U);
  EXPECT_EQ(summary.live_snapshots, 0U);
  const TopologyReport topology = AnalyzeTopology(exported);
  EXPECT_TRUE(topology.IsOrientedManifold()) << topology.Summary();
  EXPECT_EQ(topology.components, 4U);
  EXPECT_EQ(Export(dir.path(), 0, 1).triangles.size(), 12U) << "run 1's surface";
  EXPECT_EQ(Export(dir.path(), 0, 2).triangles.size(), 4U);
}

// A strip of unit squares along x at y in [0, 1], squares first..last-1;
// `flip` picks the other diagonal, as a retriangulation would.
TriangleMesh Strip(int first, int last, bool flip) {
  TriangleMesh mesh;
  for (int x = first; x <= last; ++x) {
    mesh.vertices.emplace_back(x, 0, 0);
    mesh.vertices.emplace_back(x, 1, 0);
  }
  for (int i = 0; i < last - first; ++i) {
    const std::uint32_t a = 2 * i, b = a + 2, c = a + 3, d = a + 1;  // (x,0) (x+1,0) (x+1,1) (x,1)
    if (flip) {
      mesh.triangles.push_back({a, b, d});
      mesh.triangles.push_back({b, c, d});
    } else {
      mesh.triangles.push_back({a, b, c});
      mesh.triangles.push_back({a, c, d});
    }
  }
  return mesh;
}

// One run that writes a live snapshot of `live` (its view saying that
// `retired_before` chunks were retired before it), then retires `chunk`
// (the run's first chunk number) and dies before the next snapshot.
void KilledAfterAChunk(const fs::path& dir, const TriangleMesh& live, std::uint64_t retired_before,
                       const TriangleMesh& chunk) {
  auto storage = Open(dir, false);
  ChunkStore chunks(storage.get());
  auto view = std::make_shared<MapView>(*LiveView(live, 1));
  view->next_chunk = chunks.NextIndex() + retired_before;
  SnapshotOptions options;
  options.period_s = 0;
  SnapshotWriter writer(dir, options, &chunks,
                        [&] { return std::shared_ptr<const MapView>(view); });
  ASSERT_TRUE(writer.WriteNow().has_value());
  chunks.Append(chunk);
  EXPECT_EQ(chunks.WritePending(), 1);
}

// Killed between a chunk and the next snapshot: the chunk holds a square
// that changed after the snapshot was taken. The newer chunk wins; the
// snapshot's triangles touching it are dropped, so no edge is shared by both.
TEST(ResumeTest, AChunkNewerThanTheLastSnapshotReplacesTheSurfaceItTouches) {
  testing::TempDir dir;
  // Square 2 is retriangulated, then retired, after the snapshot.
  KilledAfterAChunk(dir.path(), Strip(0, 3, false), 0, Strip(2, 3, true));
  const TriangleMesh exported = Export(dir.path());
  const TopologyReport topology = AnalyzeTopology(exported);
  EXPECT_TRUE(topology.IsOrientedManifold()) << topology.Summary();
  // Square 0 of the snapshot and the chunk's square 2; square 1 touched the
  // chunk's vertices and was live at the kill.
  EXPECT_EQ(exported.triangles.size(), 4U);
  EXPECT_EQ(topology.components, 2U);
}

// A chunk retired before the snapshot's view but stored after its record
// (a slow or retried write) is not newer: the seam stays closed.
TEST(ResumeTest, AChunkRetiredBeforeTheSnapshotKeepsTheSurfaceBesideIt) {
  testing::TempDir dir;
  KilledAfterAChunk(dir.path(), Strip(0, 2, false), 1, Strip(2, 3, true));
  const TriangleMesh exported = Export(dir.path());
  const TopologyReport topology = AnalyzeTopology(exported);
  EXPECT_TRUE(topology.IsOrientedManifold()) << topology.Summary();
  EXPECT_EQ(exported.triangles.size(), 6U);
  EXPECT_EQ(topology.components, 1U);
}

// `live` with the back-end input that carves it: a point at each vertex,
// seen by one camera, plus `extra` points.
std::shared_ptr<const MapView> CarriedView(const TriangleMesh& live, std::uint64_t version,
                                           const std::vector<Eigen::Vector3d>& extra = {}) {
  auto view = std::make_shared<MapView>(*LiveView(live, version));
  auto input = std::make_shared<MapUpdate>();
  MapCamera camera;
  camera.id = 7;
  camera.world_from_camera.translation() = Eigen::Vector3d(0, -5, 1);
  input->cameras.push_back(camera);
  std::vector<Eigen::Vector3d> points = live.vertices;
  points.insert(points.end(), extra.begin(), extra.end());
  for (std::size_t i = 0; i < points.size(); ++i) {
    MapPoint p;
    p.id = 100 + i;
    p.point_in_world = points[i];
    p.seen_by = {7};
    input->points.push_back(p);
  }
  view->live_input = input;
  return view;
}

// Run 1 stores a chunk, a live snapshot with its back-end input, and a
// chunk retired after it, then dies. Run 2 goes on from that snapshot: it
// gets its input, freezes nothing, and leaves out the frozen triangles its
// back-end would retire again. Until
// run 2 has a snapshot of its own, run 1's stays in the map; after, it is
// run 2's surface that counts.
TEST(ResumeTest, ARestartGoesOnFromTheLastLiveSnapshotInsteadOfFreezingIt) {
  testing::TempDir dir;
  SnapshotOptions options;
  options.period_s = 0;
  const TriangleMesh frozen_before = Tetrahedron({250, 0, 0});
  {
    auto storage = Open(dir.path(), false);
    ChunkStore chunks(storage.get());
    chunks.Append(frozen_before);
    EXPECT_EQ(chunks.WritePending(), 1);
    // The live region reaches the frozen tetrahedron's corners (its seam).
    std::shared_ptr<const MapView> view =
        CarriedView(Two({0, 0, 0}, {30, 0, 0}), 1, frozen_before.vertices);
    SnapshotWriter writer(dir.path(), options, &chunks, [&] { return view; });
    ASSERT_TRUE(writer.WriteNow().has_value());
    EXPECT_TRUE(fs::exists(dir / "mesh-000001.input"));
    chunks.Append(Tetrahedron({30, 0, 0}));  // retired after the snapshot
    EXPECT_EQ(chunks.WritePending(), 1);
  }
  for (int attempt = 0; attempt < 2; ++attempt) {  // the first dies before its snapshot
    auto storage = Open(dir.path(), true);
    ASSERT_TRUE(storage->Carries().has_value()) << "attempt " << attempt;
    EXPECT_EQ(storage->Carries()->run, 1U);
    EXPECT_EQ(storage->Carries()->sequence, 1U);
    EXPECT_EQ(storage->FirstChunk(), 1U) << "nothing frozen";
    EXPECT_EQ(storage->DiskStatus()["carries"]["run"], 1U);
    std::optional<MapUpdate> input = storage->TakeCarriedInput();
    ASSERT_TRUE(input.has_value());
    EXPECT_EQ(input->points.size(), 12U);
    EXPECT_EQ(input->cameras.size(), 1U);
    // Frozen triangles with all corners among them: the tetrahedron frozen
    // before the snapshot and the one retired after it.
    EXPECT_EQ(storage->CarriedSeam().size(), 8U);
    ChunkStore chunks(storage.get());
    chunks.Append(frozen_before);  // retired again by the carried-on back-end
    EXPECT_EQ(chunks.Chunks().back()->triangles, 0U);
    ExportSummary summary;
    EXPECT_EQ(Export(dir.path(), 0, std::nullopt, &summary).triangles.size(), 12U);
    EXPECT_EQ(summary.live_snapshots, 1U) << "run 1's snapshot holds the live surface still";
  }
  {
    auto storage = Open(dir.path(), true);
    ASSERT_TRUE(storage->Carries().has_value());
    EXPECT_EQ(storage->Run(), 4U);
    ChunkStore chunks(storage.get());
    std::shared_ptr<const MapView> view = CarriedView(Tetrahedron(), 1);
    SnapshotWriter writer(dir.path(), options, &chunks, [&] { return view; });
    ASSERT_TRUE(writer.WriteNow().has_value());
  }
  const StateDirectory state = LoadStateDirectory(dir.path());
  EXPECT_EQ(state.maps[0].carried_runs, (std::set<std::uint64_t>{1}));
  ExportSummary summary;
  const TriangleMesh exported = Export(dir.path(), 0, std::nullopt, &summary);
  EXPECT_EQ(exported.triangles.size(), 12U) << "two chunks and run 4's live surface";
  EXPECT_EQ(summary.live_snapshots, 1U);
  EXPECT_EQ(Export(dir.path(), 0, 1).triangles.size(), 8U) << "run 1: its chunks only";
  EXPECT_EQ(Export(dir.path(), 0, 4).triangles.size(), 4U);
  auto next = Open(dir.path(), true);
  ASSERT_TRUE(next->Carries().has_value());
  EXPECT_EQ(next->Carries()->run, 4U);
}

TEST(ResumeTest, AnInputThatCannotBeReadIsFrozenInstead) {
  testing::TempDir dir;
  {
    auto storage = Open(dir.path(), false);
    ChunkStore chunks(storage.get());
    std::shared_ptr<const MapView> view = CarriedView(Tetrahedron(), 1);
    SnapshotOptions options;
    options.period_s = 0;
    SnapshotWriter writer(dir.path(), options, &chunks, [&] { return view; });
    ASSERT_TRUE(writer.WriteNow().has_value());
  }
  std::ofstream(dir / "mesh-000001.input", std::ios::trunc) << "edgecarve-map-input 1\npoint x\n";
  auto storage = Open(dir.path(), true);
  EXPECT_FALSE(storage->Carries().has_value());
  EXPECT_FALSE(storage->TakeCarriedInput().has_value());
  EXPECT_EQ(storage->FirstChunk(), 2U) << "run 1's live surface frozen as chunk 1";
  EXPECT_EQ(storage->FrozenTriangles(), 4U);
}

TEST(ResumeTest, ANewMapLeavesTheOldOneOnDiskAndRotationSparesEarlierRuns) {
  testing::TempDir dir;
  SnapshotOptions options;
  options.period_s = 0;
  options.keep = 1;
  {
    auto storage = Open(dir.path(), false);
    ChunkStore chunks(storage.get());
    chunks.Append(Tetrahedron({250, 0, 0}));
    chunks.WritePending();
    std::shared_ptr<const MapView> view = LiveView(Tetrahedron(), 1);
    SnapshotWriter writer(dir.path(), options, &chunks, [&] { return view; });
    ASSERT_TRUE(writer.WriteNow().has_value());
    ASSERT_TRUE(writer.WriteNow().has_value());
  }
  EXPECT_FALSE(fs::exists(dir / "mesh-000001.ply"));  // rotated within run 1
  EXPECT_TRUE(fs::exists(dir / "mesh-000002.ply"));
  {
    auto storage = Open(dir.path(), /*resume=*/false);
    EXPECT_EQ(storage->Map().map, 2U);
    EXPECT_EQ(storage->FrozenTriangles(), 0U);
    ChunkStore chunks(storage.get());
    std::shared_ptr<const MapView> view = LiveView(Tetrahedron({5, 5, 5}), 1);
    SnapshotWriter writer(dir.path(), options, &chunks, [&] { return view; });
    for (int i = 0; i < 3; ++i) ASSERT_TRUE(writer.WriteNow().has_value());
  }
  EXPECT_TRUE(fs::exists(dir / "mesh-000002.ply")) << "an earlier run's snapshot was rotated";
  EXPECT_TRUE(fs::exists(dir / "mesh-000005.ply"));
  EXPECT_FALSE(fs::exists(dir / "mesh-000004.ply"));
  EXPECT_EQ(Export(dir.path(), 1).triangles.size(), 8U);
  EXPECT_EQ(Export(dir.path(), 2).triangles.size(), 4U);
  EXPECT_EQ(Export(dir.path()).vertices[0].x(), 5.0);
}

// Live sources (adopt_origin): a resumed map keeps its persisted origin even
// when the configuration names another; a replay (no adoption) with another
// origin or frame starts a new map instead.
// Live sources without a configured origin: the map is created without
// one, the first fix sets it once (an `origin` record), and a resume keeps it.
TEST(ResumeTest, AMapCreatedWithoutOriginIsAnchoredOnceAndResumedThere) {
  testing::TempDir dir;
  const GeoOrigin first_fix{48.2, 11.6, 520.0, true};
  {
    auto storage = MapStorage::Open(dir.path(), MapOptions{}, MapInfo{}, true,
                                    /*adopt_origin=*/true, "live");
    EXPECT_FALSE(storage->Map().origin.valid);
    EXPECT_TRUE(storage->SetOrigin(first_fix));
    EXPECT_FALSE(storage->SetOrigin(GeoOrigin{1.0, 2.0, 3.0, true})) << "set once";
    EXPECT_DOUBLE_EQ(storage->Map().origin.latitude_deg, 48.2);
  }
  const StateDirectory state = LoadStateDirectory(dir.path());
  ASSERT_EQ(state.maps.size(), 1U);
  EXPECT_TRUE(state.maps[0].info.origin.valid);
  EXPECT_DOUBLE_EQ(state.maps[0].info.origin.longitude_deg, 11.6);
  auto resumed = MapStorage::Open(dir.path(), MapOptions{}, MapInfo{}, true,
                                  /*adopt_origin=*/true, "live");
  EXPECT_TRUE(resumed->Resumed());
  EXPECT_DOUBLE_EQ(resumed->Map().origin.altitude_m, 520.0);
  EXPECT_FALSE(resumed->SetOrigin(GeoOrigin{1.0, 2.0, 3.0, true}));
  std::size_t records = 0;
  for (const auto& r : ReadJournal(dir.path()).records) records += r["type"] == "origin" ? 1 : 0;
  EXPECT_EQ(records, 1U);
}

TEST(ResumeTest, LiveSourcesKeepThePersistedOriginAReplayElsewhereStartsANewMap) {
  testing::TempDir dir;
  MapOptions options;
  options.min_free_mb = 0;
  { auto first = MapStorage::Open(dir.path(), options, Wanted(), true, true, "live"); }
  MapInfo elsewhere = Wanted();
  elsewhere.origin.latitude_deg += 0.01;
  {
    auto live = MapStorage::Open(dir.path(), options, elsewhere, true, true, "live");
    EXPECT_TRUE(live->Resumed());
    EXPECT_EQ(live->Map().map, 1U);
    EXPECT_DOUBLE_EQ(live->Map().origin.latitude_deg, 48.1);
  }
  {
    auto replay = MapStorage::Open(dir.path(), options, elsewhere, true, false, "replay");
    EXPECT_FALSE(replay->Resumed());
    EXPECT_EQ(replay->Map().map, 2U);
    EXPECT_DOUBLE_EQ(replay->Map().origin.latitude_deg, 48.11);
  }
  MapInfo other_frame = elsewhere;
  other_frame.frame = "kitti_odometry";
  auto again = MapStorage::Open(dir.path(), options, other_frame, true, true, "live");
  EXPECT_FALSE(again->Resumed()) << "a different frame never resumes";
  const StateDirectory state = LoadStateDirectory(dir.path());
  ASSERT_EQ(state.maps.size(), 3U);
  EXPECT_EQ(state.maps[0].runs.size(), 2U);
}

TEST(BudgetTest, ReachedBudgetStoresNoChunkCountsItAndDeletesNothing) {
  testing::TempDir dir;
  {
    auto storage = Open(dir.path(), false);
    ChunkStore chunks(storage.get());
    chunks.Append(Tetrahedron({250, 0, 0}));
    EXPECT_EQ(chunks.WritePending(), 1);
  }
  std::ofstream(dir / "filler", std::ios::binary) << std::string(3 << 20, 'x');
  MapOptions options;
  options.disk_budget_mb = 2;
  auto storage = Open(dir.path(), true, options);
  ChunkStore chunks(storage.get());
  chunks.Append(Tetrahedron({500, 0, 0}));
  EXPECT_EQ(chunks.WritePending(), 0);
  EXPECT_EQ(chunks.PendingChunks(), 0U) << "dropped from memory, not kept";
  EXPECT_TRUE(storage->BudgetReached());
  const nlohmann::json status = storage->DiskStatus();
  EXPECT_EQ(status["chunks_not_stored"], 1);
  EXPECT_EQ(status["budget_reached"], true);
  EXPECT_NE(storage->DiskStatusLine().find("disk budget reached"), std::string::npos);
  EXPECT_EQ(Export(dir.path()).triangles.size(), 4U) << "the earlier chunk is intact";
  // Space again: storing resumes.
  fs::remove(dir / "filler");
  storage->AddBytes(-(3 << 20));
  chunks.Append(Tetrahedron({750, 0, 0}));
  EXPECT_EQ(chunks.WritePending(), 1);
  EXPECT_EQ(Export(dir.path()).triangles.size(), 8U);
}

}  // namespace
}  // namespace edgecarve
