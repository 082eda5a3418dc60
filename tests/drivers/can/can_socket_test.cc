// The production CAN receive loop fed through an AF_UNIX SOCK_SEQPACKET
// socketpair, which carries can_frame/canfd_frame records and SO_TIMESTAMP
// exactly as CAN_RAW does.
#include "drivers/can/can_socket.h"

#include <gtest/gtest.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstring>

namespace edgecarve {
namespace {

class CanSocketTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_EQ(socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0, sv_), 0);
    reader_ = std::make_unique<CanSocketReader>(sv_[1], "pair0");
  }
  void TearDown() override {
    if (sv_[0] >= 0) close(sv_[0]);
  }
  int sv_[2] = {-1, -1};
  std::unique_ptr<CanSocketReader> reader_;
};

TEST_F(CanSocketTest, ClassicFdAndExtendedFramesWithKernelTime) {
  can_frame classic{};
  classic.can_id = 0x1A0;
  classic.len = 8;
  const std::uint8_t payload[8] = {0x0E, 0x10, 0x0E, 0x10, 1, 2, 3, 4};
  std::memcpy(classic.data, payload, 8);
  canfd_frame fd{};
  fd.can_id = 0x123;
  fd.len = 16;
  fd.flags = CANFD_BRS;
  for (int i = 0; i < 16; ++i) fd.data[i] = static_cast<std::uint8_t>(i);
  can_frame ext{};
  ext.can_id = 0x18FEF100 | CAN_EFF_FLAG;
  ext.len = 2;
  const TimestampNs before = RealtimeNowNs();
  ASSERT_EQ(write(sv_[0], &classic, sizeof classic), static_cast<ssize_t>(CAN_MTU));
  ASSERT_EQ(write(sv_[0], &fd, sizeof fd), static_cast<ssize_t>(CANFD_MTU));
  ASSERT_EQ(write(sv_[0], &ext, sizeof ext), static_cast<ssize_t>(CAN_MTU));
  const TimestampNs after = RealtimeNowNs();

  CanFrame f;
  ASSERT_EQ(reader_->Read(&f, 100 * kNanosPerMilli), ReadStatus::kOk);
  EXPECT_EQ(f.id, 0x1A0u);
  EXPECT_FALSE(f.fd);
  EXPECT_EQ(f.len, 8);
  EXPECT_EQ(f.data[1], 0x10);
  // SO_TIMESTAMP has microsecond resolution.
  EXPECT_GE(f.time_ns, before - kNanosPerMicro);
  EXPECT_LE(f.time_ns, after + kNanosPerMicro);
  ASSERT_EQ(reader_->Read(&f, 100 * kNanosPerMilli), ReadStatus::kOk);
  EXPECT_TRUE(f.fd);
  EXPECT_EQ(f.fd_flags, CANFD_BRS);
  EXPECT_EQ(f.len, 16);
  EXPECT_EQ(f.data[15], 15);
  ASSERT_EQ(reader_->Read(&f, 100 * kNanosPerMilli), ReadStatus::kOk);
  EXPECT_TRUE(f.extended);
  EXPECT_EQ(f.id, 0x18FEF100u);
  EXPECT_EQ(reader_->Read(&f, 20 * kNanosPerMilli), ReadStatus::kTimeout);
}

TEST_F(CanSocketTest, BadRecordsAndErrorFramesSkipped) {
  const char junk[5] = {1, 2, 3, 4, 5};
  ASSERT_EQ(write(sv_[0], junk, sizeof junk), 5);
  can_frame err{};
  err.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF;
  err.len = 8;
  ASSERT_EQ(write(sv_[0], &err, sizeof err), static_cast<ssize_t>(CAN_MTU));
  can_frame too_long{};
  too_long.can_id = 0x10;
  too_long.len = 12;
  ASSERT_EQ(write(sv_[0], &too_long, sizeof too_long), static_cast<ssize_t>(CAN_MTU));
  can_frame ok{};
  ok.can_id = 0x10;
  ok.len = 1;
  ok.data[0] = 0xAB;
  ASSERT_EQ(write(sv_[0], &ok, sizeof ok), static_cast<ssize_t>(CAN_MTU));
  CanFrame f;
  ASSERT_EQ(reader_->Read(&f, 100 * kNanosPerMilli), ReadStatus::kOk);
  EXPECT_EQ(f.data[0], 0xAB);
  EXPECT_EQ(reader_->BadRecords(), 2u);
  EXPECT_EQ(reader_->ErrorFrames(), 1u);
}

TEST_F(CanSocketTest, PeerGoneIsLost) {
  close(sv_[0]);
  sv_[0] = -1;
  CanFrame f;
  EXPECT_EQ(reader_->Read(&f, 100 * kNanosPerMilli), ReadStatus::kLost);
}

TEST(CanRawTest, OpenFailureNamesInterface) {
  try {
    close(OpenCanRawSocket("nosuchcan0"));
    GTEST_SKIP() << "unexpectedly opened";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("nosuchcan0"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace edgecarve
