// The YAML configuration file of edgecarved.
//
// One file holds every section (state_dir, log, server, snapshots, sources,
// budget, debug, frontend). Keys omitted keep their defaults. Anything else is
// an error: unknown or misspelt keys (with a suggestion), values of the wrong
// type, and values a module's Check() rejects, each reported as
// "file:line:column: section.key: reason". All problems of parsing are
// reported together; then the options are checked once and the first
// failed rule is reported at the key its OptionError names.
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

// Sets one key (dotted path, e.g. "sources.replay.path") from a command
// line value, parsed as the file's value would be; `source_name` names the
// option in messages. Throws InputError for an unknown key or a bad value.
// The options are not checked (the caller checks them once, complete).
void ApplyConfigOverride(DaemonOptions& options, const std::string& dotted_key,
                         const std::string& value, const std::string& source_name);

// The complete effective configuration as YAML (every key, defaults
// included); parsing it back yields the same options.
std::string EffectiveConfigYaml(const DaemonOptions& options);

}  // namespace edgecarve
