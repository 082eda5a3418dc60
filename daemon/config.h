// The YAML configuration file of edgecarved.
//
// One file holds every section (state_dir, log, server, snapshots, sources,
// budget, debug, frontend). Keys omitted keep their defaults. Anything else is
// an error: unknown or misspelt keys (with a suggestion), values of the wrong
// type, and values a module's Check() rejects, each reported as
// "file:line:column: section.key: reason". All problems of a file are
// reported together.
#pragma once

#include <filesystem>
#include <string>

#include "daemon/options.h"

namespace edgecarve {

// Parses YAML text; `source_name` names it in messages. Throws InputError
// whose message lists every problem, one per line.
DaemonOptions ParseConfig(const std::string& yaml_text, const std::string& source_name);

// Reads and parses a file; throws InputError (unreadable file, bad content).
DaemonOptions LoadConfigFile(const std::filesystem::path& path);

// The complete effective configuration as YAML (every key, defaults
// included); parsing it back yields the same options.
std::string EffectiveConfigYaml(const DaemonOptions& options);

}  // namespace edgecarve
