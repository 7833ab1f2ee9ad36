#include "alight/ardrone/at_command.h"

#include <fmt/format.h>

#include <bit>
#include <cassert>
#include <charconv>
#include <cmath>
#include <limits>

namespace alight::ardrone {

std::int32_t float_to_at_int(float v) { return std::bit_cast<std::int32_t>(v); }
float at_int_to_float(std::int32_t v) { return std::bit_cast<float>(v); }

namespace {

std::string sanitize(std::string_view s) {
  std::string out(s);
  for (char& c : out) {
    if (c == '"') c = '\'';
    if (c == '\r' || c == '\n') c = ' ';
  }
  return out;
}

std::string pcmd_args(const DroneCommand& u, std::int32_t extra_flags) {
  if (u.hover) return fmt::format("{},0,0,0,0", extra_flags);
  const DroneCommand c = u.clamped();
  return fmt::format(
      "{},{},{},{},{}", kPcmdProgressive | extra_flags, float_to_at_int(static_cast<float>(c.roll)),
      float_to_at_int(static_cast<float>(c.pitch)), float_to_at_int(static_cast<float>(c.gaz)),
      float_to_at_int(static_cast<float>(c.yaw)));
}

bool is_name_char(char c) { return (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_'; }

}  // namespace

std::string AtEncoder::ref(bool takeoff, bool emergency) {
  std::uint32_t v = kRefBase;
  if (takeoff) v |= kRefTakeoffBit;
  if (emergency) v |= kRefEmergencyBit;
  return fmt::format("AT*REF={},{}\r", take(), v);
}

std::string AtEncoder::pcmd(const DroneCommand& u) {
  return fmt::format("AT*PCMD={},{}\r", take(), pcmd_args(u, 0));
}

std::string AtEncoder::pcmd_mag(const DroneCommand& u, float psi, float psi_accuracy) {
  return fmt::format("AT*PCMD_MAG={},{},{},{}\r", take(), pcmd_args(u, 0), float_to_at_int(psi),
                     float_to_at_int(psi_accuracy));
}

std::string AtEncoder::ftrim() { return fmt::format("AT*FTRIM={},\r", take()); }

std::string AtEncoder::config(std::string_view key, std::string_view value) {
  return fmt::format("AT*CONFIG={},\"{}\",\"{}\"\r", take(), sanitize(key), sanitize(value));
}

std::string AtEncoder::config_ids(std::string_view session, std::string_view user,
                                  std::string_view application) {
  return fmt::format("AT*CONFIG_IDS={},\"{}\",\"{}\",\"{}\"\r", take(), sanitize(session),
                     sanitize(user), sanitize(application));
}

std::string AtEncoder::ctrl_ack() {
  return fmt::format("AT*CTRL={},{},0\r", take(), kCtrlAckControlMode);
}

std::string AtEncoder::comwdg() { return fmt::format("AT*COMWDG={}\r", take()); }

std::vector<std::string> pack_at_datagrams(const std::vector<std::string>& commands,
                                           std::size_t max_bytes) {
  std::vector<std::string> out;
  for (const auto& c : commands) {
    assert(c.size() <= max_bytes && "an AT command longer than a datagram");
    if (out.empty() || out.back().size() + c.size() > max_bytes) out.emplace_back();
    out.back() += c;
  }
  return out;
}

// --- parser -------------------------------------------------------------------------------

std::optional<std::int64_t> AtCommand::int_arg(std::size_t i) const {
  if (i >= args.size()) return std::nullopt;
  if (const auto* v = std::get_if<std::int64_t>(&args[i])) return *v;
  return std::nullopt;
}

std::optional<float> AtCommand::float_arg(std::size_t i) const {
  const auto v = int_arg(i);
  if (!v || *v < std::numeric_limits<std::int32_t>::min() ||
      *v > std::numeric_limits<std::int32_t>::max())
    return std::nullopt;
  return at_int_to_float(static_cast<std::int32_t>(*v));
}

std::optional<std::string> AtCommand::string_arg(std::size_t i) const {
  if (i >= args.size()) return std::nullopt;
  if (const auto* v = std::get_if<std::string>(&args[i])) return *v;
  return std::nullopt;
}

std::vector<AtCommand> AtParser::parse(std::string_view datagram) {
  ++stats_.datagrams;
  std::vector<AtCommand> out;
  std::size_t pos = 0;
  while (pos < datagram.size()) {
    // Separators between commands.
    const char c = datagram[pos];
    if (c == '\r' || c == '\n' || c == ' ' || c == '\t') {
      ++pos;
      continue;
    }
    const std::size_t end = datagram.find('\r', pos);
    std::string error;
    if (end == std::string_view::npos) {
      error = "command not terminated by \\r";
      ++stats_.errors;
      stats_.last_error = error;
      break;
    }
    auto cmd = parse_one(datagram.substr(pos, end - pos), &error);
    if (cmd) {
      ++stats_.commands;
      out.push_back(std::move(*cmd));
    } else {
      ++stats_.errors;
      stats_.last_error = std::move(error);
    }
    pos = end + 1;
  }
  return out;
}

// text is one command without its '\r'.
std::optional<AtCommand> AtParser::parse_one(std::string_view text, std::string* error) const {
  auto fail = [&](std::string why) -> std::optional<AtCommand> {
    *error = std::move(why);
    return std::nullopt;
  };
  if (text.substr(0, 3) != "AT*") return fail("command does not start with AT*");
  std::size_t pos = 3;
  const std::size_t name_begin = pos;
  while (pos < text.size() && is_name_char(text[pos])) ++pos;
  const std::size_t name_len = pos - name_begin;
  if (name_len == 0) return fail("empty command name");
  if (name_len > limits_.max_name_chars) return fail("command name too long");
  if (pos >= text.size() || text[pos] != '=') return fail("missing '=' after the command name");
  ++pos;

  AtCommand cmd;
  cmd.name = std::string(text.substr(name_begin, name_len));

  // Sequence number: unsigned decimal.
  std::uint32_t seq = 0;
  {
    const char* b = text.data() + pos;
    const char* e = text.data() + text.size();
    auto [p, ec] = std::from_chars(b, e, seq);
    if (ec != std::errc() || p == b) return fail("bad sequence number in AT*" + cmd.name);
    pos += static_cast<std::size_t>(p - b);
  }
  cmd.sequence = seq;

  // Arguments: ,int | ,"string"; a single trailing comma is tolerated (AT*FTRIM=5,).
  while (pos < text.size()) {
    if (text[pos] != ',') return fail("expected ',' in AT*" + cmd.name);
    ++pos;
    if (pos == text.size()) break;  // trailing comma
    if (cmd.args.size() >= limits_.max_args) return fail("too many arguments in AT*" + cmd.name);
    if (text[pos] == '"') {
      const std::size_t close = text.find('"', pos + 1);
      if (close == std::string_view::npos) return fail("unterminated string in AT*" + cmd.name);
      if (close - pos - 1 > limits_.max_string_chars) return fail("string argument too long");
      cmd.args.emplace_back(std::string(text.substr(pos + 1, close - pos - 1)));
      pos = close + 1;
    } else {
      std::int64_t v = 0;
      const char* b = text.data() + pos;
      const char* e = text.data() + text.size();
      auto [p, ec] = std::from_chars(b, e, v);
      if (ec != std::errc() || p == b) return fail("bad integer argument in AT*" + cmd.name);
      // The wire carries int32 (and REF's uint32 pattern); anything wider is malformed.
      if (v < std::numeric_limits<std::int32_t>::min() ||
          v > std::numeric_limits<std::uint32_t>::max())
        return fail("integer argument out of range in AT*" + cmd.name);
      cmd.args.emplace_back(v);
      pos += static_cast<std::size_t>(p - b);
    }
  }
  return cmd;
}

// --- decoding -----------------------------------------------------------------------------

std::optional<RefCommand> decode_ref(const AtCommand& c) {
  if (c.name != "REF" || c.args.size() != 1) return std::nullopt;
  const auto v = c.int_arg(0);
  if (!v) return std::nullopt;
  const auto bits = static_cast<std::uint32_t>(*v);
  return RefCommand{(bits & kRefTakeoffBit) != 0, (bits & kRefEmergencyBit) != 0};
}

std::optional<PcmdCommand> decode_pcmd(const AtCommand& c) {
  const bool mag = c.name == "PCMD_MAG";
  if (!(mag || c.name == "PCMD") || c.args.size() != (mag ? 7u : 5u)) return std::nullopt;
  PcmdCommand p;
  const auto flag = c.int_arg(0);
  const auto roll = c.float_arg(1), pitch = c.float_arg(2), gaz = c.float_arg(3),
             yaw = c.float_arg(4);
  if (!flag || !roll || !pitch || !gaz || !yaw) return std::nullopt;
  p.flag = static_cast<std::int32_t>(*flag);
  p.roll = *roll;
  p.pitch = *pitch;
  p.gaz = *gaz;
  p.yaw = *yaw;
  if (mag) {
    p.psi = c.float_arg(5);
    p.psi_accuracy = c.float_arg(6);
    if (!p.psi || !p.psi_accuracy) return std::nullopt;
  }
  return p;
}

DroneCommand to_drone_command(const PcmdCommand& p) {
  if ((p.flag & kPcmdProgressive) == 0) return DroneCommand::hover_in_place();
  DroneCommand u;
  u.roll = p.roll;
  u.pitch = p.pitch;
  u.gaz = p.gaz;
  u.yaw = p.yaw;
  u.hover = false;
  return u.clamped();
}

std::optional<ConfigCommand> decode_config(const AtCommand& c) {
  if (c.name != "CONFIG" || c.args.size() != 2) return std::nullopt;
  auto k = c.string_arg(0), v = c.string_arg(1);
  if (!k || !v) return std::nullopt;
  return ConfigCommand{std::move(*k), std::move(*v)};
}

std::optional<ConfigIdsCommand> decode_config_ids(const AtCommand& c) {
  if (c.name != "CONFIG_IDS" || c.args.size() != 3) return std::nullopt;
  auto s = c.string_arg(0), u = c.string_arg(1), a = c.string_arg(2);
  if (!s || !u || !a) return std::nullopt;
  return ConfigIdsCommand{std::move(*s), std::move(*u), std::move(*a)};
}

}  // namespace alight::ardrone
