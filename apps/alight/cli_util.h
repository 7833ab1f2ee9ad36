#pragma once
// Small helpers shared by the CLI commands.

#include <fmt/format.h>

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "alight/core/result.h"
#include "alight/core/rotation.h"
#include "alight/sim/flight_model.h"

namespace alight::cli {

/// Parses exactly n comma-separated numbers; `what` names the option in errors, `meaning`
/// describes the expected values (e.g. "roll,pitch in degrees").
inline Result<std::vector<double>> parse_numbers(const std::string& s, std::size_t n,
                                                 const std::string& what,
                                                 const std::string& meaning) {
  std::vector<double> v;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      std::size_t used = 0;
      const double x = std::stod(item, &used);
      if (item.find_first_not_of(" \t", used) != std::string::npos) throw std::invalid_argument(item);
      v.push_back(x);
    } catch (const std::exception&) {
      return make_error(fmt::format("{}: '{}' is not a number (expected {})", what, item, meaning));
    }
  }
  if (v.size() != n) return make_error(fmt::format("{} '{}' needs {} values: {}", what, s, n, meaning));
  return v;
}

/// `--start X,Y,YAW` (m, world; deg): the start position and heading of a simulated drone.
inline Status apply_start_option(const std::string& start, TrueDroneState& state) {
  if (start.empty()) return Ok{};
  auto v = parse_numbers(start, 3, "--start", "X,Y (m, world) and YAW (deg) of the drone");
  if (!v) return make_error(v.error());
  state.p_world_m.x() = (*v)[0];
  state.p_world_m.y() = (*v)[1];
  state.attitude_rad.yaw = deg2rad((*v)[2]);
  return Ok{};
}

inline nlohmann::json to_json(const Eigen::Vector3d& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); }

/// Rounds for JSON output (keeps lines short and diffs readable).
inline double round_to(double v, int decimals) {
  const double s = std::pow(10.0, decimals);
  return std::round(v * s) / s;
}

}  // namespace alight::cli
