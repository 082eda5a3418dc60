// One CAN or CAN FD frame as the odometry decoder sees it, whether it came
// from a CAN_RAW socket or a candump log.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "core/common/time.h"

namespace edgecarve {

struct CanFrame {
  TimestampNs time_ns = 0;    // kernel receive time (CLOCK_REALTIME) or the log's time
  std::uint32_t id = 0;       // 11- or 29-bit identifier, without flag bits
  bool extended = false;      // 29-bit identifier
  bool rtr = false;           // remote transmission request (no data)
  bool fd = false;            // CAN FD frame (up to 64 data bytes)
  std::uint8_t fd_flags = 0;  // CANFD_BRS = 1, CANFD_ESI = 2
  std::uint8_t len = 0;       // data bytes (0..8, FD 0..64)
  std::array<std::uint8_t, 64> data{};
};

// "1A0#0E10..." (candump style), for messages and tests.
std::string FormatCanFrame(const CanFrame& frame);

}  // namespace edgecarve
