#include "alight/ardrone/link_clock.h"

#include <algorithm>

namespace alight::ardrone {

TimeNs LinkClock::unwrap(TimeNs drone_ns) const {
  if (params_.wrap_ns <= 0 || !upper_ns_)
    return drone_ns + (last_drone_unwrapped_ns_ - last_drone_raw_ns_);
  const TimeNs w = params_.wrap_ns;
  TimeNs delta = (drone_ns - last_drone_raw_ns_) % w;
  if (delta < 0) delta += w;
  if (delta > w / 2) delta -= w;  // closest representative: in (-w/2, w/2]
  return last_drone_unwrapped_ns_ + delta;
}

TimeNs LinkClock::on_arrival(TimeNs drone_ns, TimeNs arrival_ns) {
  const TimeNs d = unwrap(drone_ns);
  last_drone_raw_ns_ = drone_ns;
  last_drone_unwrapped_ns_ = d;
  const TimeNs sample = arrival_ns - d;
  if (!upper_ns_) {
    upper_ns_ = sample;
  } else {
    const auto leaked =
        *upper_ns_ +
        static_cast<TimeNs>(params_.leak * static_cast<double>(arrival_ns - last_arrival_ns_));
    upper_ns_ = std::min(sample, leaked);
  }
  last_arrival_ns_ = arrival_ns;
  if (lower_ns_ && *lower_ns_ > *upper_ns_) lower_ns_.reset();  // inconsistent (clock jump)
  const TimeNs capture = std::min(d + *offset_ns(), arrival_ns);
  last_delay_ns_ = arrival_ns - capture;
  return capture;
}

void LinkClock::on_round_trip(TimeNs t_sent_ns, TimeNs drone_ns) {
  if (!upper_ns_) return;
  const TimeNs bound = t_sent_ns - unwrap(drone_ns);
  if (bound > *upper_ns_) return;  // contradicts the arrivals: ignore
  lower_ns_ = lower_ns_ ? std::max(*lower_ns_, bound) : bound;
}

std::optional<TimeNs> LinkClock::offset_ns() const {
  if (!upper_ns_) return std::nullopt;
  if (lower_ns_) return *lower_ns_ + (*upper_ns_ - *lower_ns_) / 2;
  return *upper_ns_ - params_.prior_delay_ns;
}

std::optional<TimeNs> LinkClock::to_ground(TimeNs drone_ns) const {
  if (!upper_ns_) return std::nullopt;
  return unwrap(drone_ns) + *offset_ns();
}

std::optional<TimeNs> LinkClock::latest_ground(TimeNs drone_ns) const {
  if (!upper_ns_) return std::nullopt;
  return unwrap(drone_ns) + *upper_ns_;
}

}  // namespace alight::ardrone
