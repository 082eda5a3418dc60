// A C++ fake of a V4L2 capture device behind V4l2Io, for testing the
// capture state machine: format lists and substitutions, buffer grants,
// injected ioctl failures, queued frames with chosen flags, sequence
// numbers and timestamps, and a device that vanishes and comes back.
#pragma once

#include <linux/videodev2.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstring>
#include <deque>
#include <map>
#include <thread>
#include <vector>

#include "drivers/v4l2/v4l2_io.h"

namespace edgecarve::testing {

class FakeV4l2Io final : public V4l2Io {
 public:
  struct PendingFrame {
    std::vector<std::uint8_t> data;
    std::uint32_t flags = V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC;
    std::uint32_t sequence = 0;
    timeval timestamp{};
  };

  // Device description, set by the test before Open().
  std::vector<std::uint32_t> offered = {V4L2_PIX_FMT_YUYV};
  std::map<std::uint32_t, std::uint32_t> substitute;  // S_FMT of key yields value
  int device_width = -1, device_height = -1;          // fixed size, -1 = as asked
  std::uint32_t max_buffers = 8;
  bool capture_caps = true;
  int absent_opens = 0;               // how many Open() calls fail with ENOENT
  std::map<unsigned long, int> fail;  // request -> errno, until erased

  // State visible to tests.
  bool vanished = false;
  bool streaming = false;
  int open_fds = 0, mapped = 0, poll_eintr = 0;
  std::vector<unsigned long> calls;
  std::deque<PendingFrame> frames;

  int Open(const char*, int) override {
    if (absent_opens > 0) {
      --absent_opens;
      errno = ENOENT;
      return -1;
    }
    vanished = false;
    ++open_fds;
    return 42;
  }
  int Close(int) override {
    --open_fds;
    streaming = false;
    queue_.clear();
    buffers_.clear();  // closing the last fd frees a device's buffers
    return 0;
  }
  void* Mmap(std::size_t length, int, int, int, off_t offset) override {
    const std::size_t i = static_cast<std::size_t>(offset) / 4096;
    if (i >= buffers_.size() || length != buffers_[i].size()) {
      errno = EINVAL;
      return MAP_FAILED;
    }
    ++mapped;
    return buffers_[i].data();
  }
  int Munmap(void*, std::size_t) override {
    --mapped;
    return 0;
  }
  int Poll(pollfd* fds, nfds_t, int timeout_ms) override {
    if (poll_eintr > 0) {
      --poll_eintr;
      errno = EINTR;
      return -1;
    }
    fds[0].revents = 0;
    if (vanished) {
      fds[0].revents = POLLERR;
      return 1;
    }
    if (streaming && !frames.empty() && !queue_.empty()) {
      fds[0].revents = POLLIN;
      return 1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(timeout_ms));
    return 0;
  }
  int Ioctl(int, unsigned long request, void* arg) override {
    calls.push_back(request);
    if (vanished) return Fail(ENODEV);
    if (auto it = fail.find(request); it != fail.end()) return Fail(it->second);
    switch (request) {
      case VIDIOC_QUERYCAP: {
        auto* c = static_cast<v4l2_capability*>(arg);
        std::memset(c, 0, sizeof *c);
        c->capabilities = V4L2_CAP_DEVICE_CAPS | V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING;
        c->device_caps = capture_caps ? (V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING) : 0;
        return 0;
      }
      case VIDIOC_ENUM_FMT: {
        auto* d = static_cast<v4l2_fmtdesc*>(arg);
        if (d->index >= offered.size()) return Fail(EINVAL);
        d->pixelformat = offered[d->index];
        return 0;
      }
      case VIDIOC_S_FMT: {
        if (!buffers_.empty()) return Fail(EBUSY);
        auto& p = static_cast<v4l2_format*>(arg)->fmt.pix;
        if (auto it = substitute.find(p.pixelformat); it != substitute.end())
          p.pixelformat = it->second;
        if (device_width > 0) {
          p.width = static_cast<std::uint32_t>(device_width);
          p.height = static_cast<std::uint32_t>(device_height);
        }
        const std::uint32_t bpp = p.pixelformat == V4L2_PIX_FMT_YUYV ? 2 : 1;
        p.bytesperline = p.width * bpp;
        p.sizeimage = p.bytesperline * p.height;
        format_ = p;
        return 0;
      }
      case VIDIOC_G_PARM: {
        auto* s = static_cast<v4l2_streamparm*>(arg);
        s->parm.capture.capability = V4L2_CAP_TIMEPERFRAME;
        return 0;
      }
      case VIDIOC_S_PARM:
        return 0;
      case VIDIOC_REQBUFS: {
        auto* r = static_cast<v4l2_requestbuffers*>(arg);
        if (r->memory != V4L2_MEMORY_MMAP) return Fail(EINVAL);
        if (streaming) return Fail(EBUSY);
        r->count = std::min(r->count, max_buffers);
        buffers_.assign(r->count, std::vector<std::uint8_t>(format_.sizeimage));
        queue_.clear();
        return 0;
      }
      case VIDIOC_QUERYBUF: {
        auto* b = static_cast<v4l2_buffer*>(arg);
        if (b->index >= buffers_.size()) return Fail(EINVAL);
        b->length = static_cast<std::uint32_t>(buffers_[b->index].size());
        b->m.offset = b->index * 4096;
        return 0;
      }
      case VIDIOC_QBUF:
        queue_.push_back(static_cast<v4l2_buffer*>(arg)->index);
        return 0;
      case VIDIOC_DQBUF: {
        if (!streaming || frames.empty() || queue_.empty()) return Fail(EAGAIN);
        auto* b = static_cast<v4l2_buffer*>(arg);
        const PendingFrame f = frames.front();
        frames.pop_front();
        b->index = queue_.front();
        queue_.pop_front();
        auto& dst = buffers_[b->index];
        std::memcpy(dst.data(), f.data.data(), std::min(dst.size(), f.data.size()));
        b->bytesused = static_cast<std::uint32_t>(std::min(dst.size(), f.data.size()));
        b->flags = f.flags;
        b->sequence = f.sequence;
        b->timestamp = f.timestamp;
        return 0;
      }
      case VIDIOC_STREAMON:
        streaming = true;
        return 0;
      case VIDIOC_STREAMOFF:
        streaming = false;
        queue_.clear();
        return 0;
      default:
        return Fail(ENOTTY);
    }
  }
  int Count(unsigned long request) const {
    return static_cast<int>(std::count(calls.begin(), calls.end(), request));
  }

 private:
  static int Fail(int e) {
    errno = e;
    return -1;
  }
  v4l2_pix_format format_{};
  std::vector<std::vector<std::uint8_t>> buffers_;
  std::deque<std::uint32_t> queue_;
};

}  // namespace edgecarve::testing
