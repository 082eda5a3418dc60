// "key: v1 v2 ..." text files (KITTI calibration), parsed with line numbers.
#pragma once

#include <Eigen/Core>

#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace edgecarve {

// Appends the whitespace-separated numbers of `text` to *numbers. A token is
// a number when strtod reads all of it within the range of double (and, with
// `finite_only`, it is neither inf nor nan); at the first token that is not,
// returns false with it in *bad_token.
bool ParseNumberList(const std::string& text, bool finite_only, std::vector<double>* numbers,
                     std::string* bad_token);

class KeyValueFile {
 public:
  // Throws InputError when the file cannot be read or a line has no ':'.
  static KeyValueFile Read(const std::filesystem::path& path);

  const std::filesystem::path& Path() const { return path_; }
  bool Has(const std::string& key) const { return entries_.count(key) != 0; }

  // The numbers of `key`, exactly `count` of them; throws InputError naming
  // file:line (or the file for a missing key).
  std::vector<double> Numbers(const std::string& key, std::size_t count) const;
  // The value of `key` without surrounding blanks; "" when absent.
  std::string Text(const std::string& key) const;
  Eigen::Matrix3d Matrix3(const std::string& key) const;
  Eigen::Vector3d Vector3(const std::string& key) const;
  Eigen::Matrix<double, 3, 4> Matrix3x4(const std::string& key) const;

 private:
  struct Entry {
    std::string value;
    int line = 0;
  };
  std::filesystem::path path_;
  std::map<std::string, Entry> entries_;
};

}  // namespace edgecarve
