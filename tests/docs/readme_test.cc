// README.md's shell commands work as written.
//
// The blocks are read from README.md itself at run time, never copied. Every
// fenced block tagged sh, bash, shell or console must follow (blank lines
// aside) one of these HTML comments, which GitHub does not show:
//
//   <!-- readme-test: run -->                 run it; every command must succeed
//   <!-- readme-test: run, expect: REGEX -->  ... and its output must match REGEX
//   <!-- readme-test: skip, REASON -->        not run here, for the stated reason
//
// so a new block is never silently untested. The run blocks execute in
// README order, each under `bash -e -o pipefail` (the first failing command
// fails the block), all in one scratch directory laid out like a fresh clone
// that has been built: a link to each top-level entry of the source tree and
// `build` linking to the build tree under test. Background jobs a block
// leaves are killed when it ends.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "tests/common/test_support.h"

namespace edgecarve {
namespace {

namespace fs = std::filesystem;

struct ShellBlock {
  int line = 0;        // of the opening fence, 1-based
  std::string marker;  // the readme-test comment ("" when missing)
  std::string text;
};

std::vector<ShellBlock> ShellBlocks(const fs::path& readme) {
  std::ifstream in(readme);
  EXPECT_TRUE(in) << readme;
  std::vector<ShellBlock> blocks;
  const std::regex fence(R"(^```\s*(\w*)\s*$)");
  std::string line, previous;  // previous: last non-blank line outside a block
  int number = 0;
  ShellBlock* open = nullptr;
  bool in_other_block = false;
  while (std::getline(in, line)) {
    ++number;
    std::smatch m;
    const bool is_fence = std::regex_match(line, m, fence);
    if (open != nullptr) {
      if (is_fence) {
        open = nullptr;
      } else {
        open->text += line + "\n";
      }
      continue;
    }
    if (in_other_block) {
      in_other_block = !is_fence;
      continue;
    }
    if (is_fence) {
      const std::string tag = m[1];
      if (tag == "sh" || tag == "bash" || tag == "shell" || tag == "console") {
        blocks.push_back({number, previous.rfind("<!-- readme-test:", 0) == 0 ? previous : "", ""});
        open = &blocks.back();
      } else {
        in_other_block = true;
      }
      continue;
    }
    if (line.find_first_not_of(" \t") != std::string::npos) previous = line;
  }
  return blocks;
}

// True for names the top-level .gitignore lists ("/build*/", "/drive/"):
// build trees and what the README's own commands write into a clone.
bool Ignored(const std::string& name) {
  std::ifstream in(fs::path(EDGECARVE_SOURCE_DIR) / ".gitignore");
  for (std::string line; std::getline(in, line);) {
    if (line.size() < 2 || line[0] != '/') continue;
    std::string pattern = line.substr(1);
    if (pattern.back() == '/') pattern.pop_back();
    if (!pattern.empty() && pattern.back() == '*') {
      pattern.pop_back();
      if (name.rfind(pattern, 0) == 0) return true;
    } else if (name == pattern) {
      return true;
    }
  }
  return false;
}

// Links every top-level entry of the source tree into `dir`, and `build` to
// the build tree: what a fresh clone looks like after the Quick start.
void LayOutClone(const fs::path& dir) {
  for (const auto& entry : fs::directory_iterator(EDGECARVE_SOURCE_DIR)) {
    const std::string name = entry.path().filename().string();
    if (name == ".git" || Ignored(name)) continue;
    fs::create_symlink(entry.path(), dir / name);
  }
  fs::create_directory_symlink(EDGECARVE_TEST_BINARY_DIR, dir / "build");
}

TEST(ReadmeTest, EveryShellBlockIsMarkedAndEveryRunBlockWorks) {
  const fs::path readme = fs::path(EDGECARVE_SOURCE_DIR) / "README.md";
  const std::vector<ShellBlock> blocks = ShellBlocks(readme);
  ASSERT_FALSE(blocks.empty());
  const std::regex run(R"(^<!-- readme-test: run(?:, expect: (.*?))? -->$)");
  const std::regex skip(R"(^<!-- readme-test: skip, \S.* -->$)");

  testing::TempDir dir;
  LayOutClone(dir.path());
  int ran = 0;
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    const ShellBlock& block = blocks[i];
    const std::string where = "README.md:" + std::to_string(block.line);
    std::smatch m;
    if (std::regex_match(block.marker, skip)) continue;
    if (!std::regex_match(block.marker, m, run)) {
      ADD_FAILURE() << where << ": shell block without a readme-test marker (see "
                    << "tests/docs/readme_test.cc): " << block.marker;
      continue;
    }
    const std::string expect = m[1];
    const fs::path script = dir / ("block-" + std::to_string(i) + ".sh");
    std::ofstream(script) << block.text;
    std::string output;
    // The trap ends the daemons a block starts in the background even when
    // one of its commands fails.
    const int rc = testing::RunCommand(
        "cd '" + dir.path().string() + "' && env -u EDGECARVE_SOCKET timeout -k 5 240 bash -c '" +
            "set -e -o pipefail; trap \"kill \\$(jobs -p) 2>/dev/null || true\" EXIT; . \"$0\"' '" +
            script.string() + "' </dev/null",
        &output);
    ++ran;
    std::printf("%s (exit status %d):\n%s\n", where.c_str(), rc, output.c_str());
    EXPECT_EQ(rc, 0) << where << ": the block failed; its commands:\n"
                     << block.text << "its output:\n"
                     << output;
    if (!expect.empty()) {
      EXPECT_TRUE(std::regex_search(output, std::regex(expect)))
          << where << ": output does not match /" << expect << "/:\n"
          << output;
    }
    if (rc != 0) break;  // later blocks build on this one
  }
  EXPECT_GE(ran, 1) << "README.md has no block marked readme-test: run";
}

}  // namespace
}  // namespace edgecarve
