// edgecarvectl's terminal side: the help of each command and the readable
// form of the daemon's replies (--json prints the replies unchanged).
#pragma once

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace edgecarve::ctl {

struct CommandHelp {
  const char* name;
  const char* summary;  // one line, for the overview
  const char* usage;    // "edgecarvectl [OPTIONS] status"
  const char* details;  // what it prints, its own options, examples
};

// Every command in the order of the overview (also what the bash completion
// and edgecarvectl(1) list).
const std::vector<CommandHelp>& Commands();
const CommandHelp* FindCommand(const std::string& name);

std::string OverviewText();                     // edgecarvectl --help
std::string CommandText(const CommandHelp& c);  // edgecarvectl COMMAND --help

// A STATUS reply on one screen: state, source, frames, map, origin,
// last snapshot, live inputs. Fields it does not know are left to --json.
std::string StatusText(const nlohmann::json& status);
// A STATS reply, one line per group of counters, every field included.
std::string StatsText(const nlohmann::json& stats);
// One line for a watch event (SNAPSHOT); empty for the WATCH acknowledgement.
std::string EventText(const nlohmann::json& event);

}  // namespace edgecarve::ctl
