// A parser for the DBC subset that vehicle databases use for odometry:
// BO_ (messages) and SG_ (signals: start bit, length, byte order @0/@1,
// sign, factor, offset, [min|max], unit). Everything else (BU_, CM_, VAL_,
// BA_, NS_ ...) is skipped. Multiplexed signals (M / m<n>) are parsed but
// marked, and a mapping that names one is refused (CheckSignalUsable).
//
// Bit numbering follows the DBC convention: bit b is bit (b % 8) of byte
// b / 8. Intel (@1) signals start at their least significant bit and grow
// upwards; Motorola (@0) signals start at their most significant bit and
// continue in the next byte's bit 7 after bit 0 of a byte.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "drivers/can/can_frame.h"

namespace edgecarve {

struct DbcSignal {
  std::string name;
  int start_bit = 0;
  int length = 1;             // bits, 1..64
  bool little_endian = true;  // @1 Intel; @0 Motorola
  bool is_signed = false;     // '-'
  double factor = 1.0;
  double offset = 0.0;
  double minimum = 0.0, maximum = 0.0;
  std::string unit;
  bool multiplexor = false;  // "M"
  int multiplex_value = -1;  // n of "m<n>", -1 when not multiplexed
  int line = 0;              // line in the DBC file, for messages
};

struct DbcMessage {
  std::uint32_t id = 0;  // without the extended flag (bit 31 in the file)
  bool extended = false;
  std::string name;
  int dlc = 0;
  std::vector<DbcSignal> signals;
  int line = 0;

  const DbcSignal* FindSignal(std::string_view signal_name) const;
};

class DbcDatabase {
 public:
  // Throw InputError("path:line", reason) on the first malformed BO_/SG_
  // line, a signal outside its message's bytes, or a duplicate id.
  // Lenient mode (`errors` not null): such a line is skipped instead (a bad
  // BO_ line with its signals) and its "path:line: reason" appended, so one
  // construct the subset parser does not understand does not take the whole
  // bus down; the mapping then fails only if it names a skipped signal.
  // Load still throws when the file cannot be read.
  static DbcDatabase Parse(std::string_view text, const std::string& path,
                           std::vector<std::string>* errors = nullptr);
  static DbcDatabase Load(const std::filesystem::path& path,
                          std::vector<std::string>* errors = nullptr);

  const std::string& Path() const { return path_; }
  const std::vector<DbcMessage>& Messages() const { return messages_; }
  const DbcMessage* Find(std::uint32_t id, bool extended) const;
  const DbcMessage* FindByName(std::string_view name) const;

  // Empty when the signal can be decoded on its own, else the reason with
  // the DBC file:line (multiplexed signals are not supported).
  std::string CheckSignalUsable(const DbcSignal& signal) const;

 private:
  std::string path_;
  std::vector<DbcMessage> messages_;
};

// Raw (unscaled) value of the signal's bits; sign-extended when signed.
// Requires the frame to hold the signal's bytes (SignalFits).
std::int64_t ExtractRaw(const DbcSignal& signal, const std::uint8_t* data);
bool SignalFits(const DbcSignal& signal, int data_len);
// Physical value raw * factor + offset.
double DecodeSignal(const DbcSignal& signal, const std::uint8_t* data);
// The inverse, for tests and simulators: rounds to the nearest raw value and
// saturates to the signal's bit range.
void EncodeSignal(const DbcSignal& signal, double physical, std::uint8_t* data);

}  // namespace edgecarve
