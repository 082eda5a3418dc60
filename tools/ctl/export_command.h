// `edgecarvectl export`: the whole map of a state directory (every run) as
// one binary PLY in the map's frame, read offline (no daemon needed).
#pragma once

namespace edgecarve {

// argv holds the whole command line (the "export" word included); returns
// the exit status (0, 1 unreadable state directory or output, 2 usage).
int RunExportCommand(int argc, char** argv);

extern const char* const kExportUsage;

}  // namespace edgecarve
