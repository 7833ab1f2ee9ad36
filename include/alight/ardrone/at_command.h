#pragma once
// AR.Drone 2.0 AT commands (UDP 5556): `AT*NAME=<seq>,<args>\r`, one sequence number per command,
// several commands per datagram, at most 1024 bytes per datagram (ardrone2.md, SDK ardrone_api.h).
//
// The encoder (ground station side) keeps its own sequence numbers. The parser (emulator side)
// splits a datagram into commands and parses their arguments: integers, floats sent as the int32
// with the same bits (-0.8 -> -1085485875), and quoted strings. It never throws and never reads
// out of bounds; malformed commands are skipped and counted.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "alight/drone/messages.h"

namespace alight::ardrone {

constexpr std::size_t kAtMaxDatagramBytes = 1024;  ///< the drone drops longer AT datagrams

/// AT*REF argument: a constant base with the take-off and emergency bits (SDK ardrone_api.h).
constexpr std::uint32_t kRefBase = 0x11540000u;
constexpr std::uint32_t kRefTakeoffBit = 1u << 9;    ///< set: take off / stay up; clear: land
constexpr std::uint32_t kRefEmergencyBit = 1u << 8;  ///< toggles the emergency (motors cut) state

/// AT*PCMD flag bits.
constexpr std::int32_t kPcmdProgressive = 1 << 0;  ///< clear: hover (arguments ignored)
constexpr std::int32_t kPcmdCombinedYaw = 1 << 1;
constexpr std::int32_t kPcmdAbsoluteControl = 1 << 2;  ///< PCMD_MAG: psi is a magnetic heading

/// AT*CTRL mode that acknowledges a configuration (clears state bit 6, kCommandAck).
constexpr int kCtrlAckControlMode = 5;

/// A float travels as the int32 with the same bit pattern.
std::int32_t float_to_at_int(float v);
float at_int_to_float(std::int32_t v);

/// Builds AT command strings with consecutive sequence numbers. Each call consumes one number.
class AtEncoder {
 public:
  explicit AtEncoder(std::uint32_t first_sequence = 1) : next_sequence_(first_sequence) {}

  /// AT*REF: takeoff = true takes off (or keeps flying), false lands; emergency sets bit 8.
  std::string ref(bool takeoff, bool emergency = false);
  /// AT*PCMD: u.hover sends flag 0 with zero arguments; otherwise the progressive flag and
  /// u.clamped()'s roll, pitch, gaz, yaw (wire order) as float bits.
  std::string pcmd(const DroneCommand& u);
  /// AT*PCMD_MAG: as pcmd, plus the magnetometer heading psi and its accuracy, both in [-1, 1]
  /// (fractions of 180 deg, SDK convention).
  std::string pcmd_mag(const DroneCommand& u, float psi, float psi_accuracy);
  std::string ftrim();
  /// AT*CONFIG=seq,"key","value". Quotes in key or value are not representable on the wire and
  /// are replaced by apostrophes.
  std::string config(std::string_view key, std::string_view value);
  /// AT*CONFIG_IDS=seq,"session","user","application" (multiconfig; precedes each CONFIG).
  std::string config_ids(std::string_view session, std::string_view user,
                         std::string_view application);
  /// AT*CTRL=seq,5,0: acknowledges a configuration.
  std::string ctrl_ack();
  /// AT*COMWDG=seq: resets the com watchdog (send it when state bit 30 is set).
  std::string comwdg();

  std::uint32_t next_sequence() const { return next_sequence_; }
  /// The drone accepts a restart at sequence 1 (it resets its own counter then).
  void reset_sequence(std::uint32_t next = 1) { next_sequence_ = next; }

 private:
  std::uint32_t take() { return next_sequence_++; }
  std::uint32_t next_sequence_;
};

/// Joins commands into as few datagrams as possible, each at most max_bytes, keeping order.
/// A single command longer than max_bytes goes alone in its own datagram (the caller's bug;
/// asserted in debug builds).
std::vector<std::string> pack_at_datagrams(const std::vector<std::string>& commands,
                                           std::size_t max_bytes = kAtMaxDatagramBytes);

/// One parsed argument: an integer (also the carrier of floats) or a quoted string.
using AtArg = std::variant<std::int64_t, std::string>;

struct AtCommand {
  std::string name;  ///< e.g. "PCMD", without the "AT*"
  std::uint32_t sequence = 0;
  std::vector<AtArg> args;

  /// Typed accessors; nullopt when the argument is missing or of the other kind.
  std::optional<std::int64_t> int_arg(std::size_t i) const;
  /// The float whose bits the integer argument carries (nullopt outside the int32 range).
  std::optional<float> float_arg(std::size_t i) const;
  std::optional<std::string> string_arg(std::size_t i) const;
};

/// Limits that bound the parser's work on hostile input.
struct AtParserLimits {
  std::size_t max_name_chars = 32;
  std::size_t max_args = 16;
  std::size_t max_string_chars = kAtMaxDatagramBytes;
};

struct AtParserStats {
  std::uint64_t datagrams = 0;
  std::uint64_t commands = 0;  ///< parsed successfully
  std::uint64_t errors = 0;    ///< malformed commands skipped
  std::string last_error;      ///< one line, for logs
};

class AtParser {
 public:
  explicit AtParser(AtParserLimits limits = {}) : limits_(limits) {}

  /// Parses every well-formed command in the datagram, in order. A malformed command is counted
  /// and skipped up to the next '\r'. Whitespace and '\n' between commands are ignored.
  std::vector<AtCommand> parse(std::string_view datagram);

  const AtParserStats& stats() const { return stats_; }

 private:
  std::optional<AtCommand> parse_one(std::string_view text, std::string* error) const;

  AtParserLimits limits_;
  AtParserStats stats_;
};

/// AT*REF decoded.
struct RefCommand {
  bool takeoff = false;
  bool emergency = false;
};
std::optional<RefCommand> decode_ref(const AtCommand& c);

/// AT*PCMD / AT*PCMD_MAG decoded (floats as on the wire, wire order).
struct PcmdCommand {
  std::int32_t flag = 0;
  float roll = 0, pitch = 0, gaz = 0, yaw = 0;
  std::optional<float> psi, psi_accuracy;  ///< PCMD_MAG only
};
std::optional<PcmdCommand> decode_pcmd(const AtCommand& c);
/// The command a PCMD asks for, in drone/messages.h semantics (which are the wire's own):
/// progressive flag clear -> hover; NaN components -> 0; clamped to [-1, 1].
DroneCommand to_drone_command(const PcmdCommand& p);

/// AT*CONFIG decoded: key and value.
struct ConfigCommand {
  std::string key;
  std::string value;
};
std::optional<ConfigCommand> decode_config(const AtCommand& c);

/// AT*CONFIG_IDS decoded: session, user (profile) and application ids.
struct ConfigIdsCommand {
  std::string session, user, application;
  bool operator==(const ConfigIdsCommand&) const = default;
};
std::optional<ConfigIdsCommand> decode_config_ids(const AtCommand& c);

}  // namespace alight::ardrone
