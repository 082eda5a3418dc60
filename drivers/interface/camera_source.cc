#include "drivers/interface/camera_source.h"

namespace edgecarve {

const char* ToString(ReadStatus status) {
  switch (status) {
    case ReadStatus::kOk:
      return "ok";
    case ReadStatus::kTimeout:
      return "timeout";
    case ReadStatus::kEndOfStream:
      return "end of stream";
    case ReadStatus::kLost:
      return "lost";
  }
  return "unknown";
}

}  // namespace edgecarve
