// LD_PRELOAD shim that simulates a power cut at the N-th file-system
// operation a process makes under one directory, for the write-ordering
// test (tests/reliability/power_cut_test.cc, docs/RELIABILITY.md).
//
// Counted operations on paths under POWERCUT_DIR (and on descriptors opened
// there): open/openat for writing or of a directory, write, pwrite, fsync,
// fdatasync, ftruncate, rename/renameat, mkdir, symlink. When the count
// reaches POWERCUT_AT the operation is not performed; instead what a power
// cut would lose is undone, then the process ends with _exit(86):
//  - data written to a file since its last fsync is dropped (POWERCUT_MODE
//    "drop", the default) or half of it is kept ("half": a torn write);
//  - renames, file creations, symlinks and mkdirs whose directory was not
//    fsync'ed afterwards are undone (a file a rename replaced comes back,
//    from a hard link kept in POWERCUT_BACKUP, which must be on the same
//    file system).
// Unlinks are not undone (a removed file that reappears is harmless to the
// daemon). POWERCUT_COUNT_FILE, if set, receives the number of counted
// operations at exit (to learn how many cut points a run has).
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <unistd.h>

#define MAX_FILES 4096
#define MAX_FDS 4096
#define MAX_ENTRIES 4096

struct File {
  char path[512];
  off_t synced;  // size at the last fsync (or when first opened)
  off_t size;    // size now
  int dirty;
};

// A directory entry change not yet made durable by an fsync of `dir`.
struct Entry {
  int kind;  // 1 create, 2 rename, 3 mkdir, 4 symlink
  char dir[512];
  char from[512];    // rename: old path
  char to[512];      // the new name (create/mkdir/symlink: the path)
  char backup[512];  // rename over an existing file: its hard link
  int done;
};

static struct File files[MAX_FILES];
static int nfiles;
static int fd_file[MAX_FDS];  // fd -> files index + 1, or -(1) for a directory fd
static char fd_dir[MAX_FDS][512];
static struct Entry entries[MAX_ENTRIES];
static int nentries;
static long count;
static long cut_at = -1;
static const char* root;
static size_t root_len;
static int half;
static long backups;

static int (*real_open)(const char*, int, ...);
static int (*real_openat)(int, const char*, int, ...);
static ssize_t (*real_write)(int, const void*, size_t);
static ssize_t (*real_pwrite)(int, const void*, size_t, off_t);
static int (*real_fsync)(int);
static int (*real_fdatasync)(int);
static int (*real_ftruncate)(int, off_t);
static int (*real_rename)(const char*, const char*);
static int (*real_renameat)(int, const char*, int, const char*);
static int (*real_mkdir)(const char*, mode_t);
static int (*real_symlink)(const char*, const char*);
static int (*real_close)(int);

static void Init(void) {
  if (real_open != NULL) return;
  real_open = dlsym(RTLD_NEXT, "open");
  real_openat = dlsym(RTLD_NEXT, "openat");
  real_write = dlsym(RTLD_NEXT, "write");
  real_pwrite = dlsym(RTLD_NEXT, "pwrite");
  real_fsync = dlsym(RTLD_NEXT, "fsync");
  real_fdatasync = dlsym(RTLD_NEXT, "fdatasync");
  real_ftruncate = dlsym(RTLD_NEXT, "ftruncate");
  real_rename = dlsym(RTLD_NEXT, "rename");
  real_renameat = dlsym(RTLD_NEXT, "renameat");
  real_mkdir = dlsym(RTLD_NEXT, "mkdir");
  real_symlink = dlsym(RTLD_NEXT, "symlink");
  real_close = dlsym(RTLD_NEXT, "close");
  root = getenv("POWERCUT_DIR");
  root_len = root != NULL ? strlen(root) : 0;
  const char* at = getenv("POWERCUT_AT");
  if (at != NULL) cut_at = atol(at);
  const char* mode = getenv("POWERCUT_MODE");
  half = mode != NULL && strcmp(mode, "half") == 0;
}

static void Absolute(const char* path, char* out) {
  if (path[0] == '/') {
    snprintf(out, 512, "%s", path);
  } else {
    char cwd[256];
    if (getcwd(cwd, sizeof cwd) == NULL) cwd[0] = '\0';
    snprintf(out, 512, "%s/%s", cwd, path);
  }
}

static int Inside(const char* absolute) {
  return root_len > 0 && strncmp(absolute, root, root_len) == 0 &&
         (absolute[root_len] == '/' || absolute[root_len] == '\0');
}

static void Parent(const char* path, char* out) {
  snprintf(out, 512, "%s", path);
  char* slash = strrchr(out, '/');
  if (slash != NULL && slash != out) *slash = '\0';
}

static struct File* FindFile(const char* path) {
  for (int i = 0; i < nfiles; ++i) {
    if (strcmp(files[i].path, path) == 0) return &files[i];
  }
  return NULL;
}

static void AddEntry(int kind, const char* dir, const char* from, const char* to,
                     const char* backup) {
  if (nentries >= MAX_ENTRIES) return;
  struct Entry* e = &entries[nentries++];
  e->kind = kind;
  snprintf(e->dir, sizeof e->dir, "%s", dir);
  snprintf(e->from, sizeof e->from, "%s", from != NULL ? from : "");
  snprintf(e->to, sizeof e->to, "%s", to);
  snprintf(e->backup, sizeof e->backup, "%s", backup != NULL ? backup : "");
  e->done = 0;
}

// The power cut: undo what was not durable, newest first, and die.
static void PowerCut(void) {
  for (int i = 0; i < nfiles; ++i) {
    struct File* f = &files[i];
    if (!f->dirty || f->path[0] == '\0') continue;
    off_t keep = f->synced;
    if (half && f->size > f->synced) keep = f->synced + (f->size - f->synced) / 2;
    if (truncate(f->path, keep) != 0 && errno != ENOENT) perror("powercut: truncate");
  }
  for (int i = nentries - 1; i >= 0; --i) {
    struct Entry* e = &entries[i];
    if (e->done) continue;
    if (e->kind == 2) {
      real_rename(e->to, e->from);
      if (e->backup[0] != '\0') real_rename(e->backup, e->to);
    } else if (e->kind == 3) {
      rmdir(e->to);
    } else {
      unlink(e->to);
    }
  }
  _exit(86);
}

static void Count(void) {
  ++count;
  if (count == cut_at) PowerCut();
}

static void SaveCount(void) __attribute__((destructor));
static void SaveCount(void) {
  const char* out = getenv("POWERCUT_COUNT_FILE");
  if (out == NULL) return;
  FILE* f = fopen(out, "w");
  if (f == NULL) return;
  fprintf(f, "%ld\n", count);
  fclose(f);
}

static int Track(int fd, const char* absolute, int flags, int existed) {
  if (fd < 0 || fd >= MAX_FDS) return fd;
  struct stat st;
  if (fstat(fd, &st) == 0 && S_ISDIR(st.st_mode)) {
    fd_file[fd] = -1;
    snprintf(fd_dir[fd], sizeof fd_dir[fd], "%s", absolute);
    return fd;
  }
  struct File* f = FindFile(absolute);
  if (f == NULL && nfiles < MAX_FILES) {
    f = &files[nfiles++];
    snprintf(f->path, sizeof f->path, "%s", absolute);
    f->synced = existed ? st.st_size : 0;
    f->dirty = 0;
  }
  if (f == NULL) return fd;
  f->size = st.st_size;
  if ((flags & O_TRUNC) && f->synced > 0) f->dirty = 1;
  if (!existed) {
    char dir[512];
    Parent(absolute, dir);
    AddEntry(1, dir, NULL, absolute, NULL);
  }
  fd_file[fd] = (int)(f - files) + 1;
  return fd;
}

static int OpenCommon(int dirfd, const char* path, int flags, mode_t mode, int at) {
  Init();
  char absolute[512];
  if (at && dirfd != AT_FDCWD && path[0] != '/') {
    absolute[0] = '\0';  // relative to another directory: not tracked
  } else {
    Absolute(path, absolute);
  }
  const int writing = (flags & (O_WRONLY | O_RDWR | O_CREAT | O_TRUNC)) != 0;
  const int directory = (flags & O_DIRECTORY) != 0;
  const int tracked = absolute[0] != '\0' && Inside(absolute) && (writing || directory);
  int existed = 1;
  if (tracked) {
    Count();
    struct stat st;
    existed = stat(absolute, &st) == 0;
  }
  const int fd = at ? real_openat(dirfd, path, flags, mode) : real_open(path, flags, mode);
  if (fd >= 0 && fd < MAX_FDS) fd_file[fd] = 0;
  if (tracked && fd >= 0) Track(fd, absolute, flags, existed);
  return fd;
}

int open(const char* path, int flags, ...) {
  mode_t mode = 0;
  if (flags & (O_CREAT | O_TMPFILE)) {
    va_list args;
    va_start(args, flags);
    mode = va_arg(args, mode_t);
    va_end(args);
  }
  return OpenCommon(AT_FDCWD, path, flags, mode, 0);
}
int open64(const char* path, int flags, ...) __attribute__((alias("open")));

int openat(int dirfd, const char* path, int flags, ...) {
  mode_t mode = 0;
  if (flags & (O_CREAT | O_TMPFILE)) {
    va_list args;
    va_start(args, flags);
    mode = va_arg(args, mode_t);
    va_end(args);
  }
  return OpenCommon(dirfd, path, flags, mode, 1);
}
int openat64(int dirfd, const char* path, int flags, ...) __attribute__((alias("openat")));

static struct File* FileOf(int fd) {
  if (fd < 0 || fd >= MAX_FDS || fd_file[fd] <= 0) return NULL;
  return &files[fd_file[fd] - 1];
}

ssize_t write(int fd, const void* data, size_t n) {
  Init();
  struct File* f = FileOf(fd);
  if (f == NULL) return real_write(fd, data, n);
  Count();
  const ssize_t done = real_write(fd, data, n);
  if (done > 0) {
    const off_t at = lseek(fd, 0, SEEK_CUR);
    if (at > f->size) f->size = at;
    f->dirty = 1;
  }
  return done;
}

ssize_t pwrite(int fd, const void* data, size_t n, off_t offset) {
  Init();
  struct File* f = FileOf(fd);
  if (f == NULL) return real_pwrite(fd, data, n, offset);
  Count();
  const ssize_t done = real_pwrite(fd, data, n, offset);
  if (done > 0) {
    if (offset + done > f->size) f->size = offset + done;
    f->dirty = 1;
  }
  return done;
}
ssize_t pwrite64(int fd, const void* data, size_t n, off_t offset) __attribute__((alias("pwrite")));

static int SyncCommon(int fd, int data_only) {
  Init();
  const int is_dir = fd >= 0 && fd < MAX_FDS && fd_file[fd] == -1;
  struct File* f = FileOf(fd);
  if (f == NULL && !is_dir) return data_only ? real_fdatasync(fd) : real_fsync(fd);
  Count();
  const int rc = data_only ? real_fdatasync(fd) : real_fsync(fd);
  if (rc != 0) return rc;
  if (f != NULL) {
    f->synced = f->size;
    f->dirty = 0;
  } else {
    for (int i = 0; i < nentries; ++i) {
      if (strcmp(entries[i].dir, fd_dir[fd]) == 0) entries[i].done = 1;
    }
  }
  return rc;
}

int fsync(int fd) { return SyncCommon(fd, 0); }
int fdatasync(int fd) { return SyncCommon(fd, 1); }

int ftruncate(int fd, off_t length) {
  Init();
  struct File* f = FileOf(fd);
  if (f == NULL) return real_ftruncate(fd, length);
  Count();
  const int rc = real_ftruncate(fd, length);
  if (rc == 0) {
    f->size = length;
    f->dirty = 1;
  }
  return rc;
}
int ftruncate64(int fd, off_t length) __attribute__((alias("ftruncate")));

static int RenameCommon(const char* from, const char* to) {
  char a[512], b[512];
  Absolute(from, a);
  Absolute(to, b);
  if (!Inside(b)) return real_rename(from, to);
  Count();
  char backup[512] = "";
  struct stat st;
  const char* backup_dir = getenv("POWERCUT_BACKUP");
  if (backup_dir != NULL && lstat(b, &st) == 0) {
    snprintf(backup, sizeof backup, "%s/%ld", backup_dir, backups++);
    if (link(b, backup) != 0) backup[0] = '\0';
  }
  const int rc = real_rename(from, to);
  if (rc != 0) {
    if (backup[0] != '\0') unlink(backup);
    return rc;
  }
  char dir[512];
  Parent(b, dir);
  AddEntry(2, dir, a, b, backup);
  // The file's record follows it (its unsynced data is lost at the new name).
  struct File* f = FindFile(a);
  if (f != NULL) {
    struct File* old = FindFile(b);
    if (old != NULL && old != f) old->path[0] = '\0';
    snprintf(f->path, sizeof f->path, "%s", b);
  }
  return rc;
}

int rename(const char* from, const char* to) {
  Init();
  return RenameCommon(from, to);
}

int renameat(int fromfd, const char* from, int tofd, const char* to) {
  Init();
  if ((fromfd != AT_FDCWD && from[0] != '/') || (tofd != AT_FDCWD && to[0] != '/')) {
    return real_renameat(fromfd, from, tofd, to);
  }
  return RenameCommon(from, to);
}

int mkdir(const char* path, mode_t mode) {
  Init();
  char a[512];
  Absolute(path, a);
  if (!Inside(a)) return real_mkdir(path, mode);
  Count();
  const int rc = real_mkdir(path, mode);
  if (rc == 0) {
    char dir[512];
    Parent(a, dir);
    AddEntry(3, dir, NULL, a, NULL);
  }
  return rc;
}

int symlink(const char* target, const char* path) {
  Init();
  char a[512];
  Absolute(path, a);
  if (!Inside(a)) return real_symlink(target, path);
  Count();
  const int rc = real_symlink(target, path);
  if (rc == 0) {
    char dir[512];
    Parent(a, dir);
    AddEntry(4, dir, NULL, a, NULL);
  }
  return rc;
}

int close(int fd) {
  Init();
  if (fd >= 0 && fd < MAX_FDS) fd_file[fd] = 0;
  return real_close(fd);
}
