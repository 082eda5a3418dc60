#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/common/error.h"
#include "core/mesh/mesh_topology.h"
#include "core/mesh/ply.h"
#include "daemon/chunk_store.h"
#include "daemon/map_ply.h"
#include "daemon/map_storage.h"
#include "daemon/snapshot_writer.h"
#include "daemon/state/atomic_file.h"
#include "tests/common/test_meshes.h"
#include "tests/common/test_support.h"

namespace edgecarve {
namespace {

using testing::Tetrahedron;

namespace fs = std::filesystem;

std::unique_ptr<MapStorage> OpenStorage(const fs::path& dir) {
  MapOptions options;
  options.min_free_mb = 0;
  MapInfo wanted;
  wanted.origin = GeoOrigin{48.1, 11.5, 519.0, true};
  return MapStorage::Open(dir, options, wanted, /*resume=*/false, /*adopt_origin=*/false, "test");
}

std::shared_ptr<MapView> ViewOf(const TriangleMesh& live, std::uint64_t version) {
  auto view = std::make_shared<MapView>();
  view->live = std::make_shared<const TriangleMesh>(live);
  view->origin = GeoOrigin{48.1, 11.5, 519.0, true};
  view->time_ns = 1'700'000'000'000'000'000;
  view->frames = 12;
  view->version = version;
  return view;
}

TEST(AtomicFileTest, ReplacesContentAndLeavesNoTemporary) {
  testing::TempDir dir;
  const fs::path path = dir / "a.txt";
  WriteFileAtomically(path, [](std::ostream& out) { out << "first"; });
  WriteFileAtomically(path, [](std::ostream& out) { out << "second"; });
  std::ifstream in(path);
  std::string text((std::istreambuf_iterator<char>(in)), {});
  EXPECT_EQ(text, "second");
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir.path())) ++entries;
  EXPECT_EQ(entries, 1);
}

TEST(AtomicFileTest, FailedWriteKeepsTheOldFile) {
  testing::TempDir dir;
  const fs::path path = dir / "a.txt";
  WriteFileAtomically(path, [](std::ostream& out) { out << "good"; });
  EXPECT_THROW(WriteFileAtomically(path,
                                   [](std::ostream& out) {
                                     out << "partial";
                                     throw InputError("test", "encoder failed");
                                   }),
               InputError);
  std::ifstream in(path);
  std::string text((std::istreambuf_iterator<char>(in)), {});
  EXPECT_EQ(text, "good");
  EXPECT_THROW(WriteFileAtomically(dir / "missing" / "x", [](std::ostream&) {}), InputError);
}

TEST(AtomicFileTest, SymlinkIsReplaced) {
  testing::TempDir dir;
  ReplaceSymlinkAtomically(dir / "latest", "one");
  ReplaceSymlinkAtomically(dir / "latest", "two");
  EXPECT_EQ(fs::read_symlink(dir / "latest"), "two");
}

TEST(MapPlyTest, RetiredChunksAndLiveMeshFormOneManifoldFile) {
  testing::TempDir dir;
  const auto storage = OpenStorage(dir.path());
  ChunkStore store(storage.get());
  store.Append(Tetrahedron({10, 0, 0}));
  store.Append(Tetrahedron({20, 0, 0}));
  EXPECT_EQ(store.PendingChunks(), 2U);
  EXPECT_EQ(store.WritePending(), 2);
  EXPECT_EQ(store.PendingChunks(), 0U);
  EXPECT_TRUE(fs::exists(dir / "tiles" / "+0000_+0000" / "m000001-r000001-c000001.ply"));
  auto view = ViewOf(Tetrahedron({0, 0, 0}), 1);
  view->retired = store.Chunks();
  ASSERT_EQ(view->retired.size(), 2U);
  EXPECT_EQ(view->retired[0]->mesh, nullptr);  // only on disk now

  std::ostringstream out;
  WriteMapPly(*view, MapMetadata(*view, 7), out);
  std::istringstream in(out.str());
  PlyMetadata metadata;
  const TriangleMesh mesh = ReadPly(in, "map", &metadata);
  EXPECT_EQ(mesh.vertices.size(), 12U);
  EXPECT_EQ(mesh.triangles.size(), 12U);
  const TopologyReport topology = AnalyzeTopology(mesh);
  EXPECT_TRUE(topology.IsOrientedManifold()) << topology.Summary();
  EXPECT_EQ(topology.components, 3U);
  EXPECT_EQ(topology.boundary_edges, 0U);
  EXPECT_EQ(metadata.sequence, 7U);
  EXPECT_TRUE(metadata.origin.valid);
  EXPECT_DOUBLE_EQ(metadata.origin.latitude_deg, 48.1);
  EXPECT_EQ(metadata.time_ns, view->time_ns);
  EXPECT_NEAR(mesh.vertices[0].x(), 10.0, 1e-6);  // retired first, in order
}

// ?CHANGES relies on first_version: a chunk appended after the view of
// version V was taken is first in view V + 1, and its tile pieces on disk
// keep that version (and its run and index, its id).
TEST(MapPlyTest, ChunksCarryTheVersionOfTheirFirstView) {
  testing::TempDir dir;
  const auto storage = OpenStorage(dir.path());
  ChunkStore store(storage.get());
  store.Append(Tetrahedron({10, 0, 0}));
  EXPECT_EQ(store.ChunksForView(5).size(), 1U);
  store.Append(Tetrahedron({20, 0, 0}));
  std::vector<std::shared_ptr<const RetiredChunk>> chunks = store.ChunksForView(6);
  ASSERT_EQ(chunks.size(), 2U);
  EXPECT_EQ(chunks[0]->first_version, 1U);
  EXPECT_EQ(chunks[1]->first_version, 6U);
  EXPECT_EQ(store.WritePending(), 2);
  chunks = store.Chunks();
  ASSERT_EQ(chunks.size(), 2U);
  EXPECT_EQ(chunks[1]->mesh, nullptr);
  EXPECT_EQ(chunks[1]->first_version, 6U);
  EXPECT_EQ(chunks[1]->index, 2U);
  EXPECT_EQ(chunks[1]->run, storage->Run());
}

TEST(MapPlyTest, CropKeepsTrianglesNearTheCentreAndSizeCapHolds) {
  auto view = ViewOf(Tetrahedron({0, 0, 0}), 1);
  auto far = std::make_shared<RetiredChunk>();
  far->mesh = std::make_shared<const TriangleMesh>(Tetrahedron({100, 0, 0}));
  far->vertices = 4;
  far->triangles = 4;
  view->retired.push_back(far);
  const auto part =
      EncodeMapPly(*view, MapMetadata(*view, 1), MapCrop{Eigen::Vector3d(100, 0, 0), 5.0}, 1 << 20);
  ASSERT_TRUE(part.has_value());
  std::istringstream in(*part);
  const TriangleMesh mesh = ReadPly(in, "crop");
  EXPECT_EQ(mesh.triangles.size(), 4U);
  EXPECT_GT(mesh.vertices[0].x(), 99.0);
  EXPECT_FALSE(EncodeMapPly(*view, MapMetadata(*view, 1), std::nullopt, 100).has_value());
  const auto whole = EncodeMapPly(*view, MapMetadata(*view, 1), std::nullopt, 1 << 20);
  ASSERT_TRUE(whole.has_value());
  std::istringstream whole_in(*whole);
  EXPECT_EQ(ReadPly(whole_in, "whole").triangles.size(), 8U);
}

TEST(SnapshotWriterTest, KeepsTheLastKWithAStableLatestName) {
  testing::TempDir dir;
  std::shared_ptr<const MapView> current = ViewOf(Tetrahedron({0, 0, 0}), 1);
  SnapshotOptions options;
  options.period_s = 0;  // on request only
  options.keep = 2;
  SnapshotWriter writer(dir.path(), options, nullptr, [&] { return current; });
  std::vector<std::uint64_t> events;
  writer.SetListener([&](const SnapshotEvent& e) { events.push_back(e.sequence); });
  for (int i = 0; i < 4; ++i) {
    current = ViewOf(Tetrahedron({double(i), 0, 0}), static_cast<std::uint64_t>(i + 2));
    ASSERT_TRUE(writer.WriteNow().has_value());
  }
  EXPECT_EQ(events, (std::vector<std::uint64_t>{1, 2, 3, 4}));
  EXPECT_FALSE(fs::exists(dir / "mesh-000002.ply"));
  EXPECT_TRUE(fs::exists(dir / "mesh-000003.ply"));
  EXPECT_TRUE(fs::exists(dir / "mesh-000004.ply"));
  EXPECT_EQ(fs::read_symlink(dir / "latest.ply"), "mesh-000004.ply");
  PlyMetadata metadata;
  const TriangleMesh latest = ReadPlyFile(dir / "latest.ply", &metadata);
  EXPECT_EQ(metadata.sequence, 4U);
  EXPECT_NEAR(latest.vertices[0].x(), 3.0, 1e-6);
  // A restart continues the numbering instead of overwriting.
  SnapshotWriter again(dir.path(), options, nullptr, [&] { return current; });
  const auto next = again.WriteNow();
  ASSERT_TRUE(next.has_value());
  EXPECT_EQ(next->sequence, 5U);
}

TEST(SnapshotWriterTest, PeriodicAndRequestedSnapshotsFromItsThread) {
  testing::TempDir dir;
  std::atomic<std::uint64_t> version{1};
  const auto storage = OpenStorage(dir.path());
  ChunkStore chunks(storage.get());
  SnapshotOptions options;
  options.period_s = 0.2;
  options.keep = 50;
  SnapshotWriter writer(dir.path(), options, &chunks, [&] {
    return std::shared_ptr<const MapView>(ViewOf(Tetrahedron({0, 0, 0}), version.load()));
  });
  std::atomic<int> written{0};
  writer.SetListener([&](const SnapshotEvent&) { written.fetch_add(1); });
  writer.Start();
  chunks.Append(Tetrahedron({5, 5, 5}));
  for (int i = 0; i < 40 && written.load() < 2; ++i) {
    version.fetch_add(1);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  writer.Request();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  writer.Stop();
  EXPECT_GE(written.load(), 2);
  EXPECT_EQ(chunks.PendingChunks(), 0U);  // the snapshot thread wrote the chunk
  EXPECT_EQ(writer.Stats().failures, 0U);
}

TEST(SnapshotWriterTest, UnwritableDirectoryCountsAFailureAndKeepsGoing) {
  if (geteuid() == 0) {
    // root ignores directory permissions; use a path under a regular file.
    testing::TempDir dir;
    std::ofstream(dir / "file") << "x";
    EXPECT_THROW(SnapshotWriter(dir / "file" / "sub", SnapshotOptions{}, nullptr,
                                [] { return std::shared_ptr<const MapView>(); }),
                 InputError);
    return;
  }
  testing::TempDir dir;
  std::shared_ptr<const MapView> current = ViewOf(Tetrahedron({0, 0, 0}), 1);
  SnapshotWriter writer(dir.path(), SnapshotOptions{}, nullptr, [&] { return current; });
  fs::permissions(dir.path(), fs::perms::owner_read | fs::perms::owner_exec);
  EXPECT_FALSE(writer.WriteNow().has_value());
  EXPECT_EQ(writer.Stats().failures, 1U);
  fs::permissions(dir.path(), fs::perms::owner_all);
  EXPECT_TRUE(writer.WriteNow().has_value());
}

}  // namespace
}  // namespace edgecarve
