// KittiRawDrive on small drives written by the test: the happy path, and every
// kind of bad input named with its file and line.
#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <fstream>

#include "core/common/error.h"
#include "drivers/replay/kitti_raw.h"
#include "drivers/replay/oxts.h"
#include "tests/common/test_support.h"

namespace edgecarve {
namespace {
namespace fs = std::filesystem;

constexpr int kWidth = 16;
constexpr int kHeight = 8;
constexpr int kFrames = 4;

void WriteText(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream(path) << text;
}

// A drive with camera 0 1 m in front of and 1.5 m above the IMU, looking
// forward, driving east at 10 m/s, 10 Hz.
fs::path WriteMiniDrive(const fs::path& root) {
  const fs::path date = root / "2030_01_01";
  const fs::path drive = date / "2030_01_01_drive_0001_sync";
  WriteText(date / "calib_cam_to_cam.txt",
            "calib_time: test\nS_rect_00: 16 8\n"
            "R_rect_00: 1 0 0 0 1 0 0 0 1\n"
            "P_rect_00: 10 0 8 0 0 10 4 0 0 0 1 0\n");
  WriteText(date / "calib_imu_to_velo.txt", "R: 1 0 0 0 1 0 0 0 1\nT: 0 0 -0.5\n");
  // velo: x forward, y left, z up; camera: x right, y down, z forward.
  WriteText(date / "calib_velo_to_cam.txt", "R: 0 -1 0 0 0 -1 1 0 0\nT: 0 1 -1\n");
  std::string image_times;
  std::string oxts_times;
  for (int k = 0; k < kFrames; ++k) {
    const std::string stamp =
        "2030-01-01 00:00:0" + std::to_string(k / 10) + "." + std::to_string(k % 10) + "00000000";
    image_times += stamp + "\n";
    oxts_times += stamp + "\n";
    OxtsRecord r;
    r.lat_deg = 49.0;
    r.lon_deg = 8.4 + k * 1.0 / 73000.0;  // about 1 m per frame east
    r.alt_m = 100.0;
    char name[32];
    std::snprintf(name, sizeof name, "%010d", k);
    WriteText(drive / "oxts" / "data" / (std::string(name) + ".txt"), FormatOxtsLine(r) + "\n");
    cv::Mat image(kHeight, kWidth, CV_8UC1, cv::Scalar(10 * k));
    fs::create_directories(drive / "image_00" / "data");
    cv::imwrite((drive / "image_00" / "data" / (std::string(name) + ".png")).string(), image);
  }
  WriteText(drive / "image_00" / "timestamps.txt", image_times);
  WriteText(drive / "oxts" / "timestamps.txt", oxts_times);
  return drive;
}

std::string OpenError(const fs::path& drive, const KittiRawOptions& options = {}) {
  try {
    KittiRawDrive::Open(drive, options);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(KittiRawDrive, OpensMiniDriveAndChainsPoses) {
  testing::TempDir dir;
  const auto drive = KittiRawDrive::Open(WriteMiniDrive(dir.path()));
  ASSERT_EQ(drive.NumFrames(), static_cast<std::size_t>(kFrames));
  EXPECT_EQ(drive.Intrinsics().width, kWidth);
  EXPECT_DOUBLE_EQ(drive.Intrinsics().fx, 10.0);
  EXPECT_TRUE(drive.Origin().valid);
  EXPECT_DOUBLE_EQ(drive.Origin().latitude_deg, 49.0);
  // Frame 0: IMU at the ENU origin; the camera sits 1 m ahead (east) and
  // 1.5 m up, its optical axis pointing east.
  const Rigid3d world_from_camera = drive.WorldFromCamera(0);
  EXPECT_NEAR((world_from_camera.translation() - Eigen::Vector3d(1, 0, 1.5)).norm(), 0, 1e-9);
  EXPECT_NEAR(
      (world_from_camera.linear() * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitX()).norm(), 0,
      1e-9);
  EXPECT_GT(drive.WorldFromCamera(3).translation().x(), 3.0);
  EXPECT_EQ(drive.LoadImage(2).at(3, 3), 20);
  EXPECT_EQ(drive.FrameTime(1) - drive.FrameTime(0), 100 * kNanosPerMilli);
}

TEST(KittiRawDrive, MissingCalibrationKeyNamesFile) {
  testing::TempDir dir;
  const fs::path drive = WriteMiniDrive(dir.path());
  WriteText(drive.parent_path() / "calib_imu_to_velo.txt", "R: 1 0 0 0 1 0 0 0 1\n");
  const std::string error = OpenError(drive);
  EXPECT_NE(error.find("calib_imu_to_velo.txt"), std::string::npos) << error;
  EXPECT_NE(error.find("missing calibration key 'T'"), std::string::npos) << error;
}

TEST(KittiRawDrive, NonNumericCalibrationNamesLine) {
  testing::TempDir dir;
  const fs::path drive = WriteMiniDrive(dir.path());
  WriteText(drive.parent_path() / "calib_velo_to_cam.txt", "R: 0 -1 0 0 0 -1 1 0 0\nT: 0 one -1\n");
  const std::string error = OpenError(drive);
  EXPECT_NE(error.find("calib_velo_to_cam.txt:2"), std::string::npos) << error;
}

TEST(KittiRawDrive, TruncatedOxtsRecordNamesFileAndLine) {
  testing::TempDir dir;
  const fs::path drive = WriteMiniDrive(dir.path());
  WriteText(drive / "oxts" / "data" / "0000000002.txt", "49.0 8.4 100\n");
  const std::string error = OpenError(drive);
  EXPECT_NE(error.find("0000000002.txt:1"), std::string::npos) << error;
  // A replay may skip it instead, and says which record it skipped.
  KittiRawOptions lenient;
  lenient.skip_bad_oxts_records = true;
  const auto opened = KittiRawDrive::Open(drive, lenient);
  ASSERT_EQ(opened.SkippedOxtsRecords().size(), 1U);
  EXPECT_NE(opened.SkippedOxtsRecords()[0].find("0000000002.txt:1"), std::string::npos);
  EXPECT_EQ(opened.ImuPoses().size(), static_cast<std::size_t>(kFrames - 1));
}

TEST(KittiRawDrive, TimestampsGoingBackwardsNameLine) {
  testing::TempDir dir;
  const fs::path drive = WriteMiniDrive(dir.path());
  WriteText(drive / "image_00" / "timestamps.txt",
            "2030-01-01 00:00:00.000000000\n2030-01-01 00:00:00.200000000\n"
            "2030-01-01 00:00:00.100000000\n2030-01-01 00:00:00.300000000\n");
  const std::string error = OpenError(drive);
  EXPECT_NE(error.find("timestamps.txt:3"), std::string::npos) << error;
  EXPECT_NE(error.find("backwards"), std::string::npos) << error;
}

TEST(KittiRawDrive, MalformedTimestampNamesLine) {
  testing::TempDir dir;
  const fs::path drive = WriteMiniDrive(dir.path());
  WriteText(drive / "oxts" / "timestamps.txt",
            "2030-01-01 00:00:00.000000000\n2030-01-01 00:00:00.1\nyesterday\n");
  const std::string error = OpenError(drive);
  EXPECT_NE(error.find("oxts/timestamps.txt:3"), std::string::npos) << error;
}

TEST(KittiRawDrive, CorruptAndWrongSizeImagesThrowPerFrame) {
  testing::TempDir dir;
  const fs::path drive_dir = WriteMiniDrive(dir.path());
  WriteText(drive_dir / "image_00" / "data" / "0000000001.png", "\x89PNG garbage");
  cv::imwrite((drive_dir / "image_00" / "data" / "0000000003.png").string(),
              cv::Mat(5, 5, CV_8UC1, cv::Scalar(0)));
  const auto drive = KittiRawDrive::Open(drive_dir);
  EXPECT_NO_THROW(drive.LoadImage(0));
  try {
    drive.LoadImage(1);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("0000000001.png"), std::string::npos);
  }
  try {
    drive.LoadImage(3);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("5x5"), std::string::npos) << e.what();
  }
}

TEST(KittiRawDrive, MissingImageFolderAndTooFewTimestamps) {
  testing::TempDir dir;
  const fs::path drive = WriteMiniDrive(dir.path());
  WriteText(drive / "image_00" / "timestamps.txt", "2030-01-01 00:00:00.000000000\n");
  EXPECT_NE(OpenError(drive).find("has 1 lines"), std::string::npos) << OpenError(drive);
  fs::remove_all(drive / "image_00");
  EXPECT_NE(OpenError(drive).find("image_00"), std::string::npos) << OpenError(drive);
}

TEST(KittiRawDrive, VelodyneFileOfWrongSizeThrows) {
  testing::TempDir dir;
  const fs::path drive_dir = WriteMiniDrive(dir.path());
  WriteText(drive_dir / "velodyne_points" / "data" / "0000000000.bin", std::string(20, '\0'));
  const auto drive = KittiRawDrive::Open(drive_dir);
  EXPECT_THROW(drive.LoadVelodyne(0), InputError);
  EXPECT_THROW(drive.LoadVelodyne(1), InputError);  // missing file
}

TEST(KittiRawDrive, FramesInsidePoseGapHaveNoPose) {
  testing::TempDir dir;
  const fs::path drive_dir = WriteMiniDrive(dir.path());
  fs::remove(drive_dir / "oxts" / "data" / "0000000001.txt");
  fs::remove(drive_dir / "oxts" / "data" / "0000000002.txt");
  KittiRawOptions options;
  options.skip_bad_oxts_records = true;
  options.max_pose_gap_ns = 150 * kNanosPerMilli;
  const auto drive = KittiRawDrive::Open(drive_dir, options);
  EXPECT_TRUE(drive.WorldFromCameraChecked(0).has_value());
  EXPECT_FALSE(drive.WorldFromCameraChecked(1).has_value());
  EXPECT_FALSE(drive.WorldFromCameraChecked(2).has_value());
  EXPECT_TRUE(drive.WorldFromCameraChecked(3).has_value());
}

}  // namespace
}  // namespace edgecarve
