#include "drivers/can/candump_log.h"

#include <cctype>
#include <charconv>
#include <limits>
#include <vector>

#include "core/common/error.h"
#include "core/common/log.h"

namespace edgecarve {
namespace {

int HexDigit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

std::vector<std::string_view> Tokens(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    const std::size_t b = i;
    while (i < line.size() && !std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    if (i > b) out.push_back(line.substr(b, i - b));
  }
  return out;
}

// "(sss.uuuuuu)" to ns without going through a double, which would round.
TimestampNs ParseTime(std::string_view tok, const std::string& where) {
  if (tok.size() < 3 || tok.front() != '(' || tok.back() != ')') {
    throw InputError(where, "expected (seconds.fraction), got '" + std::string(tok) + "'");
  }
  tok = tok.substr(1, tok.size() - 2);
  const std::size_t dot = tok.find('.');
  const std::string_view sec = tok.substr(0, dot);
  const std::string_view frac = dot == std::string_view::npos ? "" : tok.substr(dot + 1);
  std::int64_t s = 0;
  auto [p, ec] = std::from_chars(sec.data(), sec.data() + sec.size(), s);
  if (ec != std::errc() || p != sec.data() + sec.size() || frac.size() > 9 || s < 0 ||
      s >= std::numeric_limits<TimestampNs>::max() / kNanosPerSecond) {
    throw InputError(where, "bad timestamp '" + std::string(tok) + "'");
  }
  std::int64_t ns = 0;
  for (std::size_t i = 0; i < 9; ++i) {
    int d = 0;
    if (i < frac.size()) {
      if (!std::isdigit(static_cast<unsigned char>(frac[i]))) {
        throw InputError(where, "bad timestamp '" + std::string(tok) + "'");
      }
      d = frac[i] - '0';
    }
    ns = ns * 10 + d;
  }
  return s * kNanosPerSecond + ns;
}

}  // namespace

CandumpLine ParseCandumpLine(std::string_view line, const std::string& where) {
  const auto tok = Tokens(line);
  if (tok.size() < 3) throw InputError(where, "expected '(time) iface id#data'");
  CandumpLine out;
  out.frame.time_ns = ParseTime(tok[0], where);
  out.interface = std::string(tok[1]);
  const std::string_view f = tok[2];
  const std::size_t hash = f.find('#');
  if (hash == std::string_view::npos || hash == 0) {
    throw InputError(where, "frame '" + std::string(f) + "' has no id#data");
  }
  const std::string_view id_text = f.substr(0, hash);
  if (id_text.size() != 3 && id_text.size() != 8) {
    throw InputError(where, "id '" + std::string(id_text) + "' must have 3 or 8 hex digits");
  }
  std::uint32_t id = 0;
  for (char c : id_text) {
    const int d = HexDigit(c);
    if (d < 0) throw InputError(where, "id '" + std::string(id_text) + "' is not hex");
    id = id * 16 + static_cast<std::uint32_t>(d);
  }
  CanFrame& fr = out.frame;
  fr.extended = id_text.size() == 8;
  if ((fr.extended && id > 0x1FFFFFFF) || (!fr.extended && id > 0x7FF)) {
    throw InputError(where, "id " + std::string(id_text) + " out of range");
  }
  fr.id = id;
  std::string_view data = f.substr(hash + 1);
  std::size_t max_len = 8;
  if (!data.empty() && data.front() == '#') {
    fr.fd = true;
    max_len = 64;
    data.remove_prefix(1);
    const int flags = data.empty() ? -1 : HexDigit(data.front());
    if (flags < 0) throw InputError(where, "CAN FD frame without a flags nibble");
    fr.fd_flags = static_cast<std::uint8_t>(flags);
    data.remove_prefix(1);
  }
  if (!fr.fd && !data.empty() && (data.front() == 'R' || data.front() == 'r')) {
    fr.rtr = true;
    data.remove_prefix(1);
    if (!data.empty()) {
      const int len = HexDigit(data.front());
      if (data.size() != 1 || len < 0 || len > 8) throw InputError(where, "bad RTR length");
      fr.len = static_cast<std::uint8_t>(len);
    }
    return out;
  }
  std::size_t n = 0;
  for (std::size_t i = 0; i < data.size();) {
    if (data[i] == '.') {  // candump -L may separate bytes with dots
      ++i;
      continue;
    }
    const int hi = HexDigit(data[i]);
    const int lo = i + 1 < data.size() ? HexDigit(data[i + 1]) : -1;
    if (hi < 0 || lo < 0) throw InputError(where, "bad data bytes '" + std::string(data) + "'");
    if (n >= max_len) {
      throw InputError(where, "more than " + std::to_string(max_len) + " data bytes");
    }
    fr.data[n++] = static_cast<std::uint8_t>(hi * 16 + lo);
    i += 2;
  }
  fr.len = static_cast<std::uint8_t>(n);
  return out;
}

CandumpLogReader::CandumpLogReader(const std::filesystem::path& path)
    : path_(path.string()), in_(path) {
  if (!in_) throw InputError(path_, "cannot open candump log: " + ErrnoText(errno));
}

bool CandumpLogReader::Next(CandumpLine* out) {
  std::string line;
  while (std::getline(in_, line)) {
    ++line_no_;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    try {
      *out = ParseCandumpLine(line, FileLine(path_, line_no_));
      return true;
    } catch (const InputError& e) {
      ++bad_lines_;
      EC_LOG(kWarning, "can") << "skipping log line: " << e.what();
    }
  }
  return false;
}

}  // namespace edgecarve
