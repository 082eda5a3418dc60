/* LD_PRELOAD shim emulating one mmap-streaming V4L2 capture device, so the
 * driver's real open/ioctl/mmap/poll/close path runs on kernels without
 * V4L2 (no media subsystem, no modules in CI).
 *
 * The device node is $FAKE_V4L2_PATH (default /dev/video-fake0); its fd is
 * an eventfd (semaphore mode) that the frame clock signals when a queued
 * buffer is due, so poll/select/epoll work unmodified.
 *
 * Read at every open of the node:
 *   FAKE_V4L2_FORMAT      YUYV (default) or GREY: the only format offered
 *   FAKE_V4L2_WIDTH/HEIGHT  frame size (default 320x240); S_FMT adjusts to it
 *   FAKE_V4L2_FPS         frame rate (default 30)
 *   FAKE_V4L2_FRAMES      colon-separated raw frame files, cycled; else a ramp
 *   FAKE_V4L2_ERROR_EVERY N  every Nth frame carries V4L2_BUF_FLAG_ERROR
 *   FAKE_V4L2_SKIP_EVERY N   after every Nth frame one sequence number is skipped
 *   FAKE_V4L2_VANISH_AFTER N after N frames the device vanishes: DQBUF and
 *                         every other ioctl fail with ENODEV
 *   FAKE_V4L2_ABSENT_MS M  ... and opening the node fails with ENOENT for M ms
 *   FAKE_V4L2_VANISH_ONCE 1  vanish only the first time (the re-opened device stays)
 *   FAKE_V4L2_SHORT_EVERY N  every Nth frame is delivered with half its bytes
 *   FAKE_V4L2_EPOCH_NS T   drive mode: frame k of FAKE_V4L2_FRAMES belongs to the
 *                         CLOCK_REALTIME instant T + k / FPS; it is signalled then and
 *                         carries that time as its (monotonic) timestamp, like a camera
 *                         stamping exposures; nothing before T, the last frame after the
 *                         end. Frames the reader is late for are skipped, not queued.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <linux/videodev2.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/eventfd.h>
#include <sys/mman.h>
#include <time.h>
#include <unistd.h>

#define MAX_BUFFERS 16
#define MAX_FRAMES 64
#define OFFSET_STRIDE 0x1000000

static int (*real_open)(const char*, int, ...);
static int (*real_openat)(int, const char*, int, ...);
static int (*real_close)(int);
static int (*real_ioctl)(int, unsigned long, ...);
static void* (*real_mmap)(void*, size_t, int, int, int, off_t);
static int (*real_munmap)(void*, size_t);
static pthread_once_t once = PTHREAD_ONCE_INIT;
static pthread_mutex_t lock = PTHREAD_MUTEX_INITIALIZER;

static struct {
  int fd;
  uint32_t fourcc, width, height, bpl, size;
  double fps;
  unsigned char* buffers[MAX_BUFFERS];
  unsigned nbuffers;
  unsigned queue[MAX_BUFFERS], qhead, qlen;
  unsigned signalled; /* eventfd count not yet consumed */
  int streaming, vanished;
  unsigned long delivered;
  uint32_t sequence;
  long error_every, skip_every, vanish_after, absent_ms, short_every;
  long long epoch_ns; /* drive mode when > 0 */
  long long next_k;   /* drive mode: next frame index to deliver */
  unsigned char* frames[MAX_FRAMES];
  unsigned nframes;
  pthread_t ticker;
  int ticker_running;
} dev = {.fd = -1};
static struct timespec absent_until;
static int vanished_before; /* FAKE_V4L2_VANISH_ONCE */

int fake_v4l2_shim_active(void) { return 1; }

static void init(void) {
  real_open = dlsym(RTLD_NEXT, "open");
  real_openat = dlsym(RTLD_NEXT, "openat");
  real_close = dlsym(RTLD_NEXT, "close");
  real_ioctl = dlsym(RTLD_NEXT, "ioctl");
  real_mmap = dlsym(RTLD_NEXT, "mmap");
  real_munmap = dlsym(RTLD_NEXT, "munmap");
}

static const char* node(void) {
  const char* p = getenv("FAKE_V4L2_PATH");
  return p ? p : "/dev/video-fake0";
}
static long env_long(const char* name, long def) {
  const char* v = getenv(name);
  return v ? strtol(v, NULL, 10) : def;
}
static double now_s(clockid_t c) {
  struct timespec t;
  clock_gettime(c, &t);
  return (double)t.tv_sec + t.tv_nsec * 1e-9;
}

static void free_frames(void) {
  for (unsigned i = 0; i < dev.nframes; ++i) free(dev.frames[i]);
  dev.nframes = 0;
}

/* Loads the raw frames; a file of the wrong size is a test bug, so it is refused loudly. */
static int load_frames(void) {
  const char* list = getenv("FAKE_V4L2_FRAMES");
  if (!list) return 0;
  char *copy = strdup(list), *save = NULL;
  for (char* f = strtok_r(copy, ":", &save); f && dev.nframes < MAX_FRAMES;
       f = strtok_r(NULL, ":", &save)) {
    FILE* in = fopen(f, "rb");
    unsigned char* buf = malloc(dev.size);
    size_t got = in ? fread(buf, 1, dev.size, in) : 0;
    int extra = in ? fgetc(in) != EOF : 0;
    if (in) fclose(in);
    if (got != dev.size || extra) {
      fprintf(stderr, "fake_v4l2: %s is not a %u-byte frame\n", f, dev.size);
      free(buf);
      free(copy);
      return -1;
    }
    dev.frames[dev.nframes++] = buf;
  }
  free(copy);
  return 0;
}

static void signal_ready(void) {
  uint64_t one = 1;
  if (write(dev.fd, &one, sizeof one) == sizeof one) ++dev.signalled;
}

static long long realtime_ns(void) {
  struct timespec t;
  clock_gettime(CLOCK_REALTIME, &t);
  return (long long)t.tv_sec * 1000000000LL + t.tv_nsec;
}

/* Drive mode: the frame due at or before now (never one already delivered). */
static long long due_index(void) {
  const long long period = (long long)(1e9 / dev.fps);
  const long long now = realtime_ns();
  if (now < dev.epoch_ns) return -1;
  long long k = (now - dev.epoch_ns) / period;
  return k;
}

static void* drive_ticker(void* arg) {
  (void)arg;
  for (;;) {
    pthread_mutex_lock(&lock);
    if (!dev.ticker_running) {
      pthread_mutex_unlock(&lock);
      return NULL;
    }
    const long long period = (long long)(1e9 / dev.fps);
    const long long k = due_index();
    if (dev.streaming && !dev.vanished && k >= dev.next_k && dev.signalled < dev.qlen &&
        dev.signalled == 0)
      signal_ready();
    long long wake = dev.epoch_ns + (k < dev.next_k ? dev.next_k : k + 1) * period;
    if (k < 0) wake = dev.epoch_ns;
    pthread_mutex_unlock(&lock);
    /* Short sleeps so that a stop request or a drained queue is seen quickly. */
    const long long left = wake - realtime_ns();
    const long long nap = left < 1000000 ? 1000000 : (left > 20000000 ? 20000000 : left);
    struct timespec ts = {(time_t)(nap / 1000000000LL), (long)(nap % 1000000000LL)};
    nanosleep(&ts, NULL);
  }
}

static void* ticker(void* arg) {
  (void)arg;
  if (dev.epoch_ns > 0) return drive_ticker(arg);
  for (;;) {
    pthread_mutex_lock(&lock);
    if (!dev.ticker_running) {
      pthread_mutex_unlock(&lock);
      return NULL;
    }
    if (dev.streaming && !dev.vanished && dev.signalled < dev.qlen) signal_ready();
    const double period = 1.0 / dev.fps;
    pthread_mutex_unlock(&lock);
    struct timespec ts = {(time_t)period, (long)((period - (time_t)period) * 1e9)};
    nanosleep(&ts, NULL);
  }
}

static void stop_ticker(void) {
  if (!dev.ticker_running) return;
  dev.ticker_running = 0;
  pthread_mutex_unlock(&lock);
  pthread_join(dev.ticker, NULL);
  pthread_mutex_lock(&lock);
}

static void reset_device(void) {
  stop_ticker();
  for (unsigned i = 0; i < dev.nbuffers; ++i) free(dev.buffers[i]);
  dev.nbuffers = dev.qlen = dev.qhead = dev.signalled = 0;
  dev.streaming = 0;
  free_frames();
}

static int open_fake(void) {
  pthread_mutex_lock(&lock);
  struct timespec now;
  clock_gettime(CLOCK_MONOTONIC, &now);
  if (now.tv_sec < absent_until.tv_sec ||
      (now.tv_sec == absent_until.tv_sec && now.tv_nsec < absent_until.tv_nsec)) {
    pthread_mutex_unlock(&lock);
    errno = ENOENT;
    return -1;
  }
  if (dev.fd >= 0) {
    pthread_mutex_unlock(&lock);
    errno = EBUSY;
    return -1;
  }
  const char* fmt = getenv("FAKE_V4L2_FORMAT");
  dev.fourcc = fmt && strcmp(fmt, "GREY") == 0 ? V4L2_PIX_FMT_GREY : V4L2_PIX_FMT_YUYV;
  dev.width = (uint32_t)env_long("FAKE_V4L2_WIDTH", 320);
  dev.height = (uint32_t)env_long("FAKE_V4L2_HEIGHT", 240);
  dev.bpl = dev.width * (dev.fourcc == V4L2_PIX_FMT_YUYV ? 2 : 1);
  dev.size = dev.bpl * dev.height;
  dev.fps = (double)env_long("FAKE_V4L2_FPS", 30);
  dev.error_every = env_long("FAKE_V4L2_ERROR_EVERY", 0);
  dev.skip_every = env_long("FAKE_V4L2_SKIP_EVERY", 0);
  dev.vanish_after = env_long("FAKE_V4L2_VANISH_AFTER", 0);
  dev.absent_ms = env_long("FAKE_V4L2_ABSENT_MS", 0);
  dev.short_every = env_long("FAKE_V4L2_SHORT_EVERY", 0);
  {
    const char* e = getenv("FAKE_V4L2_EPOCH_NS");
    dev.epoch_ns = e ? strtoll(e, NULL, 10) : 0;
  }
  if (vanished_before && env_long("FAKE_V4L2_VANISH_ONCE", 0) != 0) dev.vanish_after = 0;
  dev.delivered = 0;
  dev.sequence = 0;
  dev.vanished = 0;
  if (load_frames() != 0) {
    free_frames();
    pthread_mutex_unlock(&lock);
    errno = EIO;
    return -1;
  }
  dev.fd = eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK | EFD_SEMAPHORE);
  const int fd = dev.fd;
  pthread_mutex_unlock(&lock);
  return fd;
}

static void vanish(void) {
  dev.vanished = 1;
  vanished_before = 1;
  dev.streaming = 0;
  clock_gettime(CLOCK_MONOTONIC, &absent_until);
  absent_until.tv_sec += dev.absent_ms / 1000;
  absent_until.tv_nsec += (dev.absent_ms % 1000) * 1000000L;
  if (absent_until.tv_nsec >= 1000000000L) {
    absent_until.tv_sec += 1;
    absent_until.tv_nsec -= 1000000000L;
  }
  signal_ready(); /* wake a poller so it sees the failure */
}

static void fill(unsigned char* dst, long long k) {
  if (k >= 0 && dev.nframes > 0) {
    memcpy(dst, dev.frames[k < (long long)dev.nframes ? k : (long long)dev.nframes - 1], dev.size);
    return;
  }
  if (dev.nframes > 0) {
    memcpy(dst, dev.frames[dev.delivered % dev.nframes], dev.size);
    return;
  }
  for (uint32_t i = 0; i < dev.size; ++i) dst[i] = (unsigned char)(i + dev.delivered);
}

static int fake_ioctl(unsigned long req, void* arg) {
  if (dev.vanished) return errno = ENODEV, -1;
  switch (req) {
    case VIDIOC_QUERYCAP: {
      struct v4l2_capability* c = arg;
      memset(c, 0, sizeof *c);
      strcpy((char*)c->driver, "fake_v4l2");
      strcpy((char*)c->card, "edgecarve test shim");
      c->device_caps = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING;
      c->capabilities = c->device_caps | V4L2_CAP_DEVICE_CAPS;
      return 0;
    }
    case VIDIOC_ENUM_FMT: {
      struct v4l2_fmtdesc* d = arg;
      if (d->index != 0 || d->type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return errno = EINVAL, -1;
      d->pixelformat = dev.fourcc;
      return 0;
    }
    case VIDIOC_G_FMT:
    case VIDIOC_S_FMT:
    case VIDIOC_TRY_FMT: {
      struct v4l2_format* f = arg;
      if (f->type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return errno = EINVAL, -1;
      if (req == VIDIOC_S_FMT && dev.nbuffers > 0) return errno = EBUSY, -1;
      f->fmt.pix.pixelformat = dev.fourcc;
      f->fmt.pix.width = dev.width;
      f->fmt.pix.height = dev.height;
      f->fmt.pix.bytesperline = dev.bpl;
      f->fmt.pix.sizeimage = dev.size;
      f->fmt.pix.field = V4L2_FIELD_NONE;
      return 0;
    }
    case VIDIOC_G_PARM:
    case VIDIOC_S_PARM: {
      struct v4l2_streamparm* p = arg;
      if (req == VIDIOC_S_PARM && p->parm.capture.timeperframe.denominator > 0 &&
          p->parm.capture.timeperframe.numerator > 0) {
        dev.fps = (double)p->parm.capture.timeperframe.denominator /
                  p->parm.capture.timeperframe.numerator;
      }
      memset(&p->parm, 0, sizeof p->parm);
      p->parm.capture.capability = V4L2_CAP_TIMEPERFRAME;
      p->parm.capture.timeperframe.numerator = 1000;
      p->parm.capture.timeperframe.denominator = (uint32_t)(dev.fps * 1000);
      return 0;
    }
    case VIDIOC_REQBUFS: {
      struct v4l2_requestbuffers* r = arg;
      if (r->memory != V4L2_MEMORY_MMAP) return errno = EINVAL, -1;
      if (dev.streaming) return errno = EBUSY, -1;
      for (unsigned i = 0; i < dev.nbuffers; ++i) free(dev.buffers[i]);
      dev.nbuffers = r->count > MAX_BUFFERS ? MAX_BUFFERS : r->count;
      r->count = dev.nbuffers;
      for (unsigned i = 0; i < dev.nbuffers; ++i)
        dev.buffers[i] = aligned_alloc(4096, (dev.size + 4095) / 4096 * 4096);
      dev.qlen = dev.qhead = 0;
      return 0;
    }
    case VIDIOC_QUERYBUF: {
      struct v4l2_buffer* b = arg;
      if (b->index >= dev.nbuffers) return errno = EINVAL, -1;
      b->length = dev.size;
      b->m.offset = b->index * OFFSET_STRIDE;
      b->flags = 0;
      return 0;
    }
    case VIDIOC_QBUF: {
      struct v4l2_buffer* b = arg;
      if (b->index >= dev.nbuffers || dev.qlen >= MAX_BUFFERS) return errno = EINVAL, -1;
      dev.queue[(dev.qhead + dev.qlen++) % MAX_BUFFERS] = b->index;
      return 0;
    }
    case VIDIOC_DQBUF: {
      struct v4l2_buffer* b = arg;
      uint64_t v;
      if (!dev.streaming || dev.qlen == 0 || read(dev.fd, &v, sizeof v) != sizeof v)
        return errno = EAGAIN, -1;
      --dev.signalled;
      if (dev.vanish_after > 0 && dev.delivered >= (unsigned long)dev.vanish_after) {
        vanish();
        return errno = ENODEV, -1;
      }
      const unsigned idx = dev.queue[dev.qhead];
      dev.qhead = (dev.qhead + 1) % MAX_BUFFERS;
      --dev.qlen;
      long long k = -1;
      if (dev.epoch_ns > 0) {
        k = due_index();
        if (k < dev.next_k) k = dev.next_k;
        dev.next_k = k + 1;
      }
      fill(dev.buffers[idx], k);
      memset(b, 0, sizeof *b);
      b->type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
      b->memory = V4L2_MEMORY_MMAP;
      b->index = idx;
      b->bytesused = dev.size;
      if (dev.short_every > 0 && (dev.delivered + 1) % (unsigned long)dev.short_every == 0)
        b->bytesused = dev.size / 2;
      b->length = dev.size;
      b->field = V4L2_FIELD_NONE;
      b->flags = V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | V4L2_BUF_FLAG_TSTAMP_SRC_EOF;
      ++dev.delivered;
      if (dev.error_every > 0 && dev.delivered % (unsigned long)dev.error_every == 0)
        b->flags |= V4L2_BUF_FLAG_ERROR;
      b->sequence = dev.sequence++;
      if (dev.skip_every > 0 && dev.delivered % (unsigned long)dev.skip_every == 0) ++dev.sequence;
      double t = now_s(CLOCK_MONOTONIC);
      if (k >= 0) {
        /* The frame's drive time, on the monotonic clock as V4L2 reports it. */
        const long long due = dev.epoch_ns + k * (long long)(1e9 / dev.fps);
        t += (double)(due - realtime_ns()) * 1e-9;
      }
      b->timestamp.tv_sec = (time_t)t;
      b->timestamp.tv_usec = (suseconds_t)((t - (double)(time_t)t) * 1e6);
      return 0;
    }
    case VIDIOC_STREAMON:
      if (dev.nbuffers == 0) return errno = EINVAL, -1;
      dev.streaming = 1;
      if (!dev.ticker_running) {
        dev.ticker_running = 1;
        pthread_create(&dev.ticker, NULL, ticker, NULL);
      }
      return 0;
    case VIDIOC_STREAMOFF: {
      dev.streaming = 0;
      dev.qlen = dev.qhead = 0;
      uint64_t v;
      while (read(dev.fd, &v, sizeof v) == sizeof v) {
      }
      dev.signalled = 0;
      return 0;
    }
    default:
      return errno = ENOTTY, -1;
  }
}

static int wants_fake(const char* path) { return path && strcmp(path, node()) == 0; }

int open(const char* path, int flags, ...) {
  pthread_once(&once, init);
  if (wants_fake(path)) return open_fake();
  va_list ap;
  va_start(ap, flags);
  const mode_t mode = (flags & (O_CREAT | O_TMPFILE)) ? va_arg(ap, mode_t) : 0;
  va_end(ap);
  return real_open(path, flags, mode);
}
int open64(const char* path, int flags, ...) {
  va_list ap;
  va_start(ap, flags);
  const mode_t mode = (flags & (O_CREAT | O_TMPFILE)) ? va_arg(ap, mode_t) : 0;
  va_end(ap);
  return open(path, flags, mode);
}
int openat(int dirfd, const char* path, int flags, ...) {
  pthread_once(&once, init);
  if (wants_fake(path)) return open_fake();
  va_list ap;
  va_start(ap, flags);
  const mode_t mode = (flags & (O_CREAT | O_TMPFILE)) ? va_arg(ap, mode_t) : 0;
  va_end(ap);
  return real_openat(dirfd, path, flags, mode);
}
int openat64(int dirfd, const char* path, int flags, ...) {
  va_list ap;
  va_start(ap, flags);
  const mode_t mode = (flags & (O_CREAT | O_TMPFILE)) ? va_arg(ap, mode_t) : 0;
  va_end(ap);
  return openat(dirfd, path, flags, mode);
}

int close(int fd) {
  pthread_once(&once, init);
  pthread_mutex_lock(&lock);
  if (fd >= 0 && fd == dev.fd) {
    reset_device();
    dev.fd = -1;
    pthread_mutex_unlock(&lock);
    return real_close(fd);
  }
  pthread_mutex_unlock(&lock);
  return real_close(fd);
}

int ioctl(int fd, unsigned long req, ...) {
  pthread_once(&once, init);
  va_list ap;
  va_start(ap, req);
  void* arg = va_arg(ap, void*);
  va_end(ap);
  pthread_mutex_lock(&lock);
  if (fd >= 0 && fd == dev.fd) {
    const int r = fake_ioctl(req, arg);
    const int e = errno;
    pthread_mutex_unlock(&lock);
    errno = e;
    return r;
  }
  pthread_mutex_unlock(&lock);
  return real_ioctl(fd, req, arg);
}

void* mmap(void* addr, size_t len, int prot, int flags, int fd, off_t off) {
  pthread_once(&once, init);
  pthread_mutex_lock(&lock);
  if (fd >= 0 && fd == dev.fd) {
    const unsigned idx = (unsigned)(off / OFFSET_STRIDE);
    void* p =
        (idx < dev.nbuffers && len <= dev.size && !dev.vanished) ? dev.buffers[idx] : MAP_FAILED;
    pthread_mutex_unlock(&lock);
    if (p == MAP_FAILED) errno = dev.vanished ? ENODEV : EINVAL;
    return p;
  }
  pthread_mutex_unlock(&lock);
  return real_mmap(addr, len, prot, flags, fd, off);
}
void* mmap64(void* addr, size_t len, int prot, int flags, int fd, off_t off) {
  return mmap(addr, len, prot, flags, fd, off);
}

int munmap(void* addr, size_t len) {
  pthread_once(&once, init);
  pthread_mutex_lock(&lock);
  for (unsigned i = 0; i < dev.nbuffers; ++i) {
    if (dev.buffers[i] == addr) {
      pthread_mutex_unlock(&lock);
      return 0; /* the shim owns the memory until REQBUFS/close */
    }
  }
  pthread_mutex_unlock(&lock);
  return real_munmap(addr, len);
}
