// The reference of the YAML configuration: every key the schema
// (daemon/config_schema.h) accepts, with its type, default, unit and meaning.
//
// Keys, types, defaults and enum choices come from walking the schema over a
// default DaemonOptions, so the manual page edgecarved.yaml(5), generated
// from this at build time (`edgecarved --print-config-reference`), lists
// exactly what the parser accepts. Only the prose is kept beside it, in
// config_descriptions.cc, keyed by the dotted path; a test fails when a key
// has no description or a description names no key.
#pragma once

#include <string>
#include <vector>

namespace edgecarve {

struct ConfigKeyReference {
  std::string path;  // dotted, e.g. "sources.replay.rate"
  std::string type;  // "number", "integer", "boolean", "string", "list of numbers", ...
  std::vector<std::string> choices;  // the accepted names of an enumeration, else empty
  std::string default_value;         // as YAML, the way the effective configuration prints it
  std::string unit;                  // from the description table or the key's suffix; "" = none
  std::string description;           // "" when config_descriptions.cc has none
};

// Every key of the schema in schema order.
std::vector<ConfigKeyReference> ConfigReference();

// Description entries whose pattern matches no key of the schema.
std::vector<std::string> UnusedConfigDescriptions();

// The KEYS part of edgecarved.yaml(5) in scdoc syntax: one subsection per
// section of the file, each key with its type, default, unit and meaning.
std::string ConfigReferenceScdoc();

// One described key pattern: a dotted path whose segments may be "*" (any
// one segment), its unit ("" = from the key's suffix) and its meaning.
struct ConfigKeyText {
  std::string pattern;
  std::string unit;
  std::string text;
};
const std::vector<ConfigKeyText>& ConfigKeyTexts();  // config_descriptions.cc

// ConfigKeyTexts() and the texts of every registered backend's keys
// (BackendInfo::texts) under their sections.
const std::vector<ConfigKeyText>& AllConfigKeyTexts();

}  // namespace edgecarve
