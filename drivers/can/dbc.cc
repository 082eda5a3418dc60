#include "drivers/can/dbc.h"

#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

#include "core/common/error.h"

namespace edgecarve {
namespace {

constexpr std::uint32_t kExtendedFlag = 0x80000000u;
constexpr int kMaxBits = 64 * 8;

// Bit positions of a signal, least significant first.
std::vector<int> BitPositions(const DbcSignal& s) {
  std::vector<int> bits(static_cast<std::size_t>(s.length));
  if (s.little_endian) {
    for (int k = 0; k < s.length; ++k) bits[k] = s.start_bit + k;
  } else {
    int pos = s.start_bit;
    for (int k = s.length - 1; k >= 0; --k) {
      bits[k] = pos;
      pos = (pos % 8 == 0) ? pos + 15 : pos - 1;
    }
  }
  return bits;
}

// A small cursor over one line; every Expect* throws with file:line.
class LineScanner {
 public:
  LineScanner(std::string_view line, std::string where) : s_(line), where_(std::move(where)) {}

  void SkipSpace() {
    while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_]))) ++i_;
  }
  bool AtEnd() {
    SkipSpace();
    return i_ >= s_.size();
  }
  bool Peek(char c) {
    SkipSpace();
    return i_ < s_.size() && s_[i_] == c;
  }
  void Expect(char c, const char* what) {
    SkipSpace();
    if (i_ >= s_.size() || s_[i_] != c) Fail(std::string("expected '") + c + "' " + what);
    ++i_;
  }
  std::string Identifier(const char* what) {
    SkipSpace();
    const std::size_t b = i_;
    while (i_ < s_.size() && (std::isalnum(static_cast<unsigned char>(s_[i_])) || s_[i_] == '_'))
      ++i_;
    if (b == i_) Fail(std::string("expected ") + what);
    return std::string(s_.substr(b, i_ - b));
  }
  template <typename T>
  T Number(const char* what) {
    SkipSpace();
    T value{};
    const char* first = s_.data() + i_;
    const char* last = s_.data() + s_.size();
    auto [ptr, ec] = std::from_chars(first, last, value);
    if (ec != std::errc() || ptr == first) Fail(std::string("expected a number for ") + what);
    i_ += static_cast<std::size_t>(ptr - first);
    return value;
  }
  char Char(const char* what) {
    if (i_ >= s_.size()) Fail(std::string("expected ") + what);
    return s_[i_++];
  }
  std::string Quoted(const char* what) {
    Expect('"', what);
    const std::size_t b = i_;
    while (i_ < s_.size() && s_[i_] != '"') ++i_;
    if (i_ >= s_.size()) Fail(std::string("unterminated string for ") + what);
    return std::string(s_.substr(b, i_++ - b));
  }
  [[noreturn]] void Fail(const std::string& what) const {
    throw InputError(where_, what + " (column " + std::to_string(i_ + 1) + ")");
  }

 private:
  std::string_view s_;
  std::string where_;
  std::size_t i_ = 0;
};

DbcMessage ParseMessage(LineScanner& sc, int line) {
  DbcMessage m;
  m.line = line;
  sc.Identifier("BO_");
  const auto raw_id = sc.Number<std::uint32_t>("message id");
  m.extended = (raw_id & kExtendedFlag) != 0;
  m.id = raw_id & ~kExtendedFlag;
  if (!m.extended && m.id > 0x7FF) sc.Fail("standard id above 0x7FF without the extended flag");
  if (m.id > 0x1FFFFFFF) sc.Fail("id above 29 bits");
  m.name = sc.Identifier("message name");
  sc.Expect(':', "after the message name");
  m.dlc = sc.Number<int>("DLC");
  if (m.dlc < 0 || m.dlc > 64) sc.Fail("DLC " + std::to_string(m.dlc) + " outside 0..64");
  return m;
}

DbcSignal ParseSignal(LineScanner& sc, int line, const DbcMessage& msg) {
  DbcSignal s;
  s.line = line;
  sc.Identifier("SG_");
  s.name = sc.Identifier("signal name");
  if (!sc.Peek(':')) {
    const std::string mux = sc.Identifier("multiplexer indicator or ':'");
    if (mux == "M") {
      s.multiplexor = true;
    } else if (mux.size() >= 2 && mux[0] == 'm') {
      std::string digits = mux.substr(1);
      if (!digits.empty() && digits.back() == 'M') digits.pop_back();  // extended mux "m3M"
      int v = -1;
      auto [p, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), v);
      if (ec != std::errc() || p != digits.data() + digits.size()) {
        sc.Fail("bad multiplexer indicator '" + mux + "'");
      }
      s.multiplex_value = v;
    } else {
      sc.Fail("bad multiplexer indicator '" + mux + "'");
    }
  }
  sc.Expect(':', "after the signal name");
  s.start_bit = sc.Number<int>("start bit");
  sc.Expect('|', "between start bit and length");
  s.length = sc.Number<int>("length");
  sc.Expect('@', "before the byte order");
  const char order = sc.Char("byte order 0 or 1");
  if (order != '0' && order != '1') sc.Fail("byte order must be @0 (Motorola) or @1 (Intel)");
  s.little_endian = order == '1';
  const char sign = sc.Char("sign + or -");
  if (sign != '+' && sign != '-') sc.Fail("value type must be '+' or '-'");
  s.is_signed = sign == '-';
  sc.Expect('(', "before factor,offset");
  s.factor = sc.Number<double>("factor");
  sc.Expect(',', "between factor and offset");
  s.offset = sc.Number<double>("offset");
  sc.Expect(')', "after factor,offset");
  sc.Expect('[', "before [min|max]");
  s.minimum = sc.Number<double>("minimum");
  sc.Expect('|', "between min and max");
  s.maximum = sc.Number<double>("maximum");
  sc.Expect(']', "after [min|max]");
  s.unit = sc.Quoted("unit");
  // Receivers follow; they do not matter for decoding.

  if (s.length < 1 || s.length > 64)
    sc.Fail("signal length " + std::to_string(s.length) + " outside 1..64");
  if (s.start_bit < 0 || s.start_bit >= kMaxBits) sc.Fail("start bit outside the frame");
  if (!std::isfinite(s.factor) || s.factor == 0.0) sc.Fail("factor must be finite and non-zero");
  for (int b : BitPositions(s)) {
    if (b < 0 || b >= msg.dlc * 8) {
      sc.Fail("signal " + s.name + " (" + std::to_string(s.start_bit) + "|" +
              std::to_string(s.length) + "@" + order + ") does not fit message " + msg.name +
              " of " + std::to_string(msg.dlc) + " bytes");
    }
  }
  return s;
}

}  // namespace

std::string FormatCanFrame(const CanFrame& f) {
  std::ostringstream s;
  s << std::uppercase << std::hex;
  s.width(f.extended ? 8 : 3);
  s.fill('0');
  s << f.id << (f.fd ? "##" : "#");
  if (f.fd) s << static_cast<int>(f.fd_flags);
  if (f.rtr) return s.str() + "R";
  for (int i = 0; i < f.len; ++i) {
    s.width(2);
    s << static_cast<int>(f.data[i]);
  }
  return s.str();
}

const DbcSignal* DbcMessage::FindSignal(std::string_view signal_name) const {
  for (const auto& s : signals)
    if (s.name == signal_name) return &s;
  return nullptr;
}

DbcDatabase DbcDatabase::Parse(std::string_view text, const std::string& path,
                               std::vector<std::string>* errors) {
  DbcDatabase db;
  db.path_ = path;
  int line_no = 0;
  DbcMessage* current = nullptr;
  bool skipping_message = false;  // lenient mode: after a malformed BO_ line
  while (!text.empty()) {
    const std::size_t nl = text.find('\n');
    std::string_view line = text.substr(0, nl);
    text = nl == std::string_view::npos ? std::string_view() : text.substr(nl + 1);
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    std::size_t first = line.find_first_not_of(" \t");
    if (first == std::string_view::npos) continue;
    const std::string_view body = line.substr(first);
    LineScanner sc(body, FileLine(path, line_no));
    const bool is_message = body.starts_with("BO_ ");
    try {
      if (is_message) {
        current = nullptr;  // a bad BO_ line takes its signals with it
        DbcMessage m = ParseMessage(sc, line_no);
        for (const auto& other : db.messages_) {
          if (other.id == m.id && other.extended == m.extended) {
            sc.Fail("duplicate message id " + std::to_string(m.id) + " (first at line " +
                    std::to_string(other.line) + ")");
          }
        }
        db.messages_.push_back(std::move(m));
        current = &db.messages_.back();
      } else if (body.starts_with("SG_ ")) {
        if (current == nullptr) {
          // In lenient mode the signals of a skipped message are skipped silently.
          if (errors != nullptr && skipping_message) continue;
          sc.Fail("SG_ before any BO_");
        }
        DbcSignal s = ParseSignal(sc, line_no, *current);
        if (current->FindSignal(s.name)) sc.Fail("duplicate signal " + s.name);
        current->signals.push_back(std::move(s));
      } else if (!body.starts_with("SG_MUL_VAL_")) {
        // Any other section ends the signal list of the current message.
        current = nullptr;
        skipping_message = false;
      }
      if (is_message) skipping_message = false;
    } catch (const InputError& e) {
      if (errors == nullptr) throw;
      errors->push_back(e.what());
      if (is_message) skipping_message = true;
    }
  }
  return db;
}

DbcDatabase DbcDatabase::Load(const std::filesystem::path& path, std::vector<std::string>* errors) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), "cannot open DBC file: " + ErrnoText(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  return Parse(ss.str(), path.string(), errors);
}

const DbcMessage* DbcDatabase::Find(std::uint32_t id, bool extended) const {
  for (const auto& m : messages_)
    if (m.id == id && m.extended == extended) return &m;
  return nullptr;
}

const DbcMessage* DbcDatabase::FindByName(std::string_view name) const {
  for (const auto& m : messages_)
    if (m.name == name) return &m;
  return nullptr;
}

std::string DbcDatabase::CheckSignalUsable(const DbcSignal& signal) const {
  if (signal.multiplexor || signal.multiplex_value >= 0) {
    return FileLine(path_, signal.line) + ": signal " + signal.name +
           " is multiplexed, which is not supported for odometry";
  }
  return {};
}

bool SignalFits(const DbcSignal& signal, int data_len) {
  for (int b : BitPositions(signal))
    if (b >= data_len * 8) return false;
  return true;
}

std::int64_t ExtractRaw(const DbcSignal& signal, const std::uint8_t* data) {
  std::uint64_t raw = 0;
  const auto bits = BitPositions(signal);
  for (int k = 0; k < signal.length; ++k) {
    const int b = bits[k];
    if ((data[b / 8] >> (b % 8)) & 1u) raw |= std::uint64_t{1} << k;
  }
  if (signal.is_signed && signal.length < 64 && (raw >> (signal.length - 1)) & 1u) {
    raw |= ~std::uint64_t{0} << signal.length;
  }
  return static_cast<std::int64_t>(raw);
}

double DecodeSignal(const DbcSignal& signal, const std::uint8_t* data) {
  const std::int64_t raw = ExtractRaw(signal, data);
  const double value = signal.is_signed ? static_cast<double>(raw)
                                        : static_cast<double>(static_cast<std::uint64_t>(raw));
  return value * signal.factor + signal.offset;
}

void EncodeSignal(const DbcSignal& signal, double physical, std::uint8_t* data) {
  double raw = std::round((physical - signal.offset) / signal.factor);
  const int n = signal.length;
  const double lo = signal.is_signed ? -std::ldexp(1.0, n - 1) : 0.0;
  // Above 2^53 the bound is not representable; stay strictly inside it so
  // the conversion to an integer below is defined.
  const double hi = std::nextafter(std::ldexp(1.0, signal.is_signed ? n - 1 : n), 0.0);
  if (!(raw >= lo)) raw = lo;  // also maps NaN to the low end
  if (raw > hi) raw = std::floor(hi);
  const std::uint64_t bits_value = signal.is_signed
                                       ? static_cast<std::uint64_t>(static_cast<std::int64_t>(raw))
                                       : static_cast<std::uint64_t>(raw);
  const auto bits = BitPositions(signal);
  for (int k = 0; k < n; ++k) {
    const int b = bits[k];
    const std::uint8_t mask = static_cast<std::uint8_t>(1u << (b % 8));
    if ((bits_value >> k) & 1u) {
      data[b / 8] |= mask;
    } else {
      data[b / 8] &= static_cast<std::uint8_t>(~mask);
    }
  }
}

}  // namespace edgecarve
