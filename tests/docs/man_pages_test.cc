// The manual pages as built: they render, edgecarved.yaml(5) lists exactly
// the keys and defaults `edgecarved --check-config` accepts, and
// edgecarvectl(1) and the bash completion know every command.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include "daemon/config.h"
#include "daemon/config_reference.h"
#include "tests/common/backend_support.h"
#include "tests/common/test_support.h"

namespace edgecarve {
namespace {

namespace fs = std::filesystem;
using testing::RunCommand;

fs::path ManDir() { return fs::path(EDGECARVE_TEST_BINARY_DIR) / "docs" / "man"; }

// The page as `man` shows it, plain text, wide enough that no key wraps.
std::string Rendered(const std::string& page) {
  const fs::path path = ManDir() / page;
  EXPECT_TRUE(fs::exists(path)) << path << " missing: build the target man_pages";
  std::string text;
  EXPECT_EQ(RunCommand("MANWIDTH=250 man --no-hyphenation --no-justification -l '" + path.string() +
                           "' 2>/dev/null",
                       &text),
            0)
      << text;
  return text;
}

// "key = default" lines of the rendered KEYS section, in page order.
std::vector<std::pair<std::string, std::string>> KeysOfPage(const std::string& text) {
  std::vector<std::pair<std::string, std::string>> keys;
  const std::regex line(R"(^ {7}([a-z0-9_]+(?:\.[a-z0-9_]+)*) = (.*)$)");
  std::istringstream in(text);
  std::string l;
  bool in_keys = false;
  while (std::getline(in, l)) {
    if (!l.empty() && l[0] != ' ') in_keys = l == "KEYS";
    std::smatch m;
    if (in_keys && std::regex_match(l, m, line)) keys.emplace_back(m[1], m[2]);
  }
  return keys;
}

// Every scalar or list of the effective configuration, by dotted path.
void Flatten(const YAML::Node& node, const std::string& prefix,
             std::map<std::string, YAML::Node>& out) {
  for (auto it = node.begin(); it != node.end(); ++it) {
    const std::string key = prefix + it->first.Scalar();
    if (it->second.IsMap()) {
      Flatten(it->second, key + ".", out);
    } else {
      out[key] = it->second;
    }
  }
}

// Lists compare element by element as numbers, scalars as YAML scalars.
std::string Canonical(const YAML::Node& node) {
  if (node.IsSequence()) {
    std::string s = "[";
    for (const auto& item : node) s += std::to_string(item.as<double>()) + ",";
    return s + "]";
  }
  return node.Scalar();
}

TEST(ManPagesTest, EveryConfigKeyIsDescribedAndEveryDescriptionIsAKey) {
  std::string missing;
  for (const ConfigKeyReference& key : ConfigReference()) {
    if (key.description.empty()) missing += " " + key.path;
  }
  EXPECT_EQ(missing, "") << "keys without a description in daemon/config_descriptions.cc";
  std::string unused;
  for (const std::string& pattern : UnusedConfigDescriptions()) unused += " " + pattern;
  EXPECT_EQ(unused, "") << "descriptions in daemon/config_descriptions.cc that match no key";
}

TEST(ManPagesTest, ConfigPageListsExactlyTheKeysAndDefaultsCheckConfigAccepts) {
  const auto page = KeysOfPage(Rendered("edgecarved.yaml.5"));
  ASSERT_GT(page.size(), 100U);

  // The parser's effective configuration (its own walk of the schema, the
  // emitter's) gives the keys and default values to compare with.
  std::map<std::string, YAML::Node> effective;
  Flatten(YAML::Load(EffectiveConfigYaml(DaemonOptions{})), "", effective);
  std::map<std::string, std::string> documented;
  for (const auto& [key, value] : page) {
    EXPECT_TRUE(documented.emplace(key, value).second) << "listed twice: " << key;
  }
  for (const auto& [key, node] : effective) {
    const auto it = documented.find(key);
    if (it == documented.end()) {
      ADD_FAILURE() << "accepted but not in edgecarved.yaml(5): " << key;
      continue;
    }
    EXPECT_EQ(Canonical(YAML::Load(it->second)), Canonical(node)) << key << " default";
  }
  for (const auto& [key, value] : documented) {
    EXPECT_EQ(effective.count(key), 1U) << "in edgecarved.yaml(5) but not accepted: " << key;
  }

  // The page's keys with the page's defaults, nested back into a file, are
  // what the installed command accepts; one misspelt key is not.
  YAML::Node root;
  for (const auto& [key, value] : page) {
    std::vector<std::string> parts;
    std::stringstream path(key);
    for (std::string part; std::getline(path, part, '.');) parts.push_back(part);
    YAML::Node node = root;
    for (std::size_t i = 0; i + 1 < parts.size(); ++i) node.reset(node[parts[i]]);
    node[parts.back()] = YAML::Load(value);
  }
  testing::TempDir dir;
  YAML::Emitter out;
  out << root;
  std::ofstream(dir / "all.yaml") << out.c_str() << "\n";
  const std::string daemon = testing::BuiltProgram("edgecarved").string();
  std::string output;
  EXPECT_EQ(
      RunCommand("'" + daemon + "' --check-config '" + (dir / "all.yaml").string() + "'", &output),
      0)
      << output;
  EXPECT_NE(output.find("valid"), std::string::npos) << output;
  std::ofstream(dir / "typo.yaml") << out.c_str() << "\nstate_dri: /tmp\n";
  EXPECT_EQ(
      RunCommand("'" + daemon + "' --check-config '" + (dir / "typo.yaml").string() + "'", &output),
      1)
      << output;
  EXPECT_NE(output.find("state_dri: unknown key (did you mean 'state_dir'?)"), std::string::npos)
      << output;
}

TEST(ManPagesTest, ConfigPageExampleIsAValidConfiguration) {
  const std::string text = Rendered("edgecarved.yaml.5");
  // The EXAMPLE section's literal block, dedented.
  std::istringstream in(text);
  std::string l, yaml;
  bool in_example = false;
  std::size_t indent = std::string::npos;
  std::vector<std::string> lines;
  while (std::getline(in, l)) {
    if (!l.empty() && l[0] != ' ') in_example = l == "EXAMPLE";
    if (!in_example || l == "EXAMPLE" || l.find_first_not_of(' ') == std::string::npos) continue;
    indent = std::min(indent, l.find_first_not_of(' '));
    lines.push_back(l);
  }
  ASSERT_FALSE(lines.empty());
  for (const std::string& line : lines) yaml += line.substr(indent) + "\n";
  if (!testing::UnbuiltBackends(yaml).empty())
    GTEST_SKIP() << "the example uses a backend not built here";
  EXPECT_NO_THROW(ParseConfig(yaml, "edgecarved.yaml(5) EXAMPLE")) << yaml;
  EXPECT_NO_THROW(ParseConfig(yaml, "example").Check()) << yaml;
}

TEST(ManPagesTest, DaemonAndCtlPagesRender) {
  const std::string daemon = Rendered("edgecarved.8");
  EXPECT_NE(daemon.find("edgecarved - incremental edge-point mapping daemon"), std::string::npos);
  EXPECT_NE(daemon.find("--check-config"), std::string::npos);
  const std::string ctl = Rendered("edgecarvectl.1");
  EXPECT_NE(ctl.find("edgecarvectl - query a running edgecarved"), std::string::npos);
}

TEST(ManPagesTest, CtlPageAndCompletionKnowEveryCommandOfTheHelp) {
  std::string help;
  ASSERT_EQ(RunCommand("'" + testing::BuiltProgram("edgecarvectl").string() + "' --help", &help),
            0);
  std::vector<std::string> commands;
  const std::regex command_line(R"(^  ([a-z]+) {2,}\S)");
  std::istringstream in(help);
  bool in_commands = false;
  for (std::string l; std::getline(in, l);) {
    if (l == "Commands:") in_commands = true;
    if (l.empty()) in_commands = false;
    std::smatch m;
    if (in_commands && std::regex_search(l, m, command_line)) commands.push_back(m[1]);
  }
  ASSERT_GE(commands.size(), 5U) << help;
  const std::string page = Rendered("edgecarvectl.1");
  std::ifstream completion_file(fs::path(EDGECARVE_SOURCE_DIR) / "tools/ctl/edgecarvectl.bash");
  const std::string completion((std::istreambuf_iterator<char>(completion_file)), {});
  std::smatch listed;
  ASSERT_TRUE(std::regex_search(completion, listed, std::regex("commands=\"([^\"]*)\"")));
  for (const std::string& c : commands) {
    EXPECT_TRUE(std::regex_search(page, std::regex("\n {7}" + c + "( |\n)")))
        << "edgecarvectl(1) has no entry for " << c;
    EXPECT_NE((" " + listed[1].str() + " ").find(" " + c + " "), std::string::npos)
        << "tools/ctl/edgecarvectl.bash does not complete " << c;
    std::string command_help;
    EXPECT_EQ(
        RunCommand("'" + testing::BuiltProgram("edgecarvectl").string() + "' " + c + " --help",
                   &command_help),
        0);
    EXPECT_EQ(command_help.rfind("Usage: ", 0), 0U) << c << ": " << command_help;
  }
}

}  // namespace
}  // namespace edgecarve
