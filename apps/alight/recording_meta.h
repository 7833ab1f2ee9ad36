#pragma once
// meta.json of an `alight ardrone record` folder (flight_recording.h), as the CLI reads it.

#include <ctime>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "alight/ardrone/flight_recording.h"
#include "alight/camera/camera_model.h"

namespace alight::cli {

/// Now, in UTC, ISO 8601 to the second (meta.json "started_utc").
inline std::string utc_now_iso() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof(buf), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

/// The camera a recording starts with (meta.json "camera"); front when unknown.
inline CameraId recording_start_camera(const std::string& dir) {
  std::ifstream f(std::filesystem::path(dir) / ardrone::recording_files::kMeta);
  if (!f) return CameraId::kFront;
  const auto j = nlohmann::json::parse(f, nullptr, /*allow_exceptions=*/false);
  if (j.is_object() && j.contains("camera") && j["camera"].is_string())
    if (auto c = parse_camera_id(j["camera"].get<std::string>())) return *c;
  return CameraId::kFront;
}

}  // namespace alight::cli
