// Durable, atomic replacement of files in one directory.
//
// The content goes to "<dir>/.<name>.tmp.<pid>", which is fsync'ed, closed
// and renamed over "<dir>/<name>"; then the directory is fsync'ed so that the
// rename itself survives a power cut. Readers see the old or the new file,
// never a torn one. On any error the temporary file is removed and
// InputError (path + errno text) is thrown; the old file stays intact.
#pragma once

#include <filesystem>
#include <functional>
#include <ostream>
#include <string>

namespace edgecarve {

// `write` fills the stream; a failed stream or an exception aborts the write.
void WriteFileAtomically(const std::filesystem::path& path,
                         const std::function<void(std::ostream&)>& write);

// Points symlink `link` at `target` (a name relative to the link's
// directory) by renaming a fresh temporary symlink over it.
void ReplaceSymlinkAtomically(const std::filesystem::path& link, const std::string& target);

// fsync of a directory (after renames or unlinks in it).
void SyncDirectory(const std::filesystem::path& dir);

// True for the name of a temporary file of WriteFileAtomically or
// ReplaceSymlinkAtomically (".<name>.tmp.<pid>") whose process no longer
// exists: a write that a crash interrupted, never part of any map.
bool IsAbandonedTemporary(const std::string& file_name);

}  // namespace edgecarve
