#include "drivers/replay/key_value_file.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "core/common/error.h"

namespace edgecarve {

bool ParseNumberList(const std::string& text, bool finite_only, std::vector<double>* numbers,
                     std::string* bad_token) {
  std::istringstream tokens(text);
  std::string token;
  while (tokens >> token) {
    char* end = nullptr;
    errno = 0;
    const double value = std::strtod(token.c_str(), &end);
    if (end != token.c_str() + token.size() || errno == ERANGE ||
        (finite_only && !std::isfinite(value))) {
      *bad_token = token;
      return false;
    }
    numbers->push_back(value);
  }
  return true;
}

KeyValueFile KeyValueFile::Read(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path.string(), "cannot open: " + ErrnoText(errno));
  KeyValueFile file;
  file.path_ = path;
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const auto colon = line.find(':');
    if (colon == std::string::npos) {
      throw InputError(FileLine(path.string(), line_number), "expected 'key: values'");
    }
    const std::string key = line.substr(0, colon);
    file.entries_[key] = Entry{line.substr(colon + 1), line_number};
  }
  if (in.bad()) throw InputError(path.string(), "read error: " + ErrnoText(errno));
  return file;
}

std::vector<double> KeyValueFile::Numbers(const std::string& key, std::size_t count) const {
  const auto it = entries_.find(key);
  if (it == entries_.end()) {
    throw InputError(path_.string(), "missing calibration key '" + key + "'");
  }
  const std::string where = FileLine(path_.string(), it->second.line);
  std::vector<double> numbers;
  std::string token;
  if (!ParseNumberList(it->second.value, /*finite_only=*/false, &numbers, &token)) {
    throw InputError(where, "'" + key + "' has a non-numeric value '" + token + "'");
  }
  if (numbers.size() != count) {
    throw InputError(where, "'" + key + "' has " + std::to_string(numbers.size()) +
                                " numbers, expected " + std::to_string(count));
  }
  return numbers;
}

std::string KeyValueFile::Text(const std::string& key) const {
  const auto it = entries_.find(key);
  if (it == entries_.end()) return {};
  const std::string& v = it->second.value;
  const std::size_t first = v.find_first_not_of(" \t\r");
  if (first == std::string::npos) return {};
  return v.substr(first, v.find_last_not_of(" \t\r") - first + 1);
}

Eigen::Matrix3d KeyValueFile::Matrix3(const std::string& key) const {
  const auto n = Numbers(key, 9);
  Eigen::Matrix3d m;
  m << n[0], n[1], n[2], n[3], n[4], n[5], n[6], n[7], n[8];
  return m;
}

Eigen::Vector3d KeyValueFile::Vector3(const std::string& key) const {
  const auto n = Numbers(key, 3);
  return {n[0], n[1], n[2]};
}

Eigen::Matrix<double, 3, 4> KeyValueFile::Matrix3x4(const std::string& key) const {
  const auto n = Numbers(key, 12);
  Eigen::Matrix<double, 3, 4> m;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) m(r, c) = n[static_cast<std::size_t>(r * 4 + c)];
  }
  return m;
}

}  // namespace edgecarve
