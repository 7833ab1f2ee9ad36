#pragma once
// Capture times for what the drone sends: maps the drone's own clock (the navdata time option,
// the PaVE timestamp) onto the ground station's clock and so estimates the link delay of every
// message. Pure; the driver feeds it arrival times it read from its clock.
//
// Method. With ground = drone + theta (theta: the unknown clock offset), every message stamped
// d on the drone and arriving at a bounds theta from above: theta <= a - d (the delay is
// positive). The lower envelope of a - d over time is the tightest such bound (it equals theta
// plus the smallest delay seen); it leaks upwards slowly (leak) so that clock drift and a route
// that got slower are followed. Every acknowledged request bounds theta from below: a CONFIG
// sent at ground time s and first seen acknowledged in the packet stamped d_ack was received no
// later than d_ack, so theta >= s - d_ack. The estimate is the midpoint of the two bounds
// (symmetric links, as NTP assumes); without a round trip yet it is the upper bound minus a
// prior one-way delay. The capture time is d + theta, never later than the arrival. One-way
// delays cannot be told apart from clock offsets without a round trip: the residual error is
// half the asymmetry of the link plus the drone's time between receiving a CONFIG and sending the
// next navdata (5 ms at 200 Hz).

#include <optional>

#include "alight/core/time.h"

namespace alight::ardrone {

struct LinkClockParams {
  double leak = 2e-4;                     ///< upper bound's rise per ns of arrival time (0.2 ms/s)
  TimeNs wrap_ns = 0;                     ///< the drone clock wraps with this period (0: never)
  TimeNs prior_delay_ns = 10 * kNsPerMs;  ///< one-way delay assumed before any round trip
};

class LinkClock {
 public:
  LinkClock() = default;
  explicit LinkClock(LinkClockParams p) : params_(p) {}

  /// A message stamped drone_ns (raw, possibly wrapped) arrived at arrival_ns (ground clock).
  /// Returns its estimated capture time on the ground clock.
  TimeNs on_arrival(TimeNs drone_ns, TimeNs arrival_ns);
  /// A request sent at t_sent_ns (ground) was first seen done in the message stamped drone_ns.
  void on_round_trip(TimeNs t_sent_ns, TimeNs drone_ns);

  /// Ground time of a drone time (raw, unwrapped against the last arrival); nullopt before the
  /// first arrival.
  std::optional<TimeNs> to_ground(TimeNs drone_ns) const;
  /// The latest ground time a message stamped drone_ns can have been captured at (drone time
  /// plus the upper bound of theta): what a decision that must not call a late message early
  /// uses, since to_ground() can be early by half the round trip's width.
  std::optional<TimeNs> latest_ground(TimeNs drone_ns) const;
  bool synced() const { return upper_ns_.has_value(); }
  bool has_round_trip() const { return lower_ns_.has_value(); }
  /// The last message's estimated delay (arrival - capture), ns.
  TimeNs last_delay_ns() const { return last_delay_ns_; }
  /// Bounds and estimate of theta (ground - drone), ns; for logs and tests.
  std::optional<TimeNs> offset_ns() const;
  std::optional<TimeNs> upper_bound_ns() const { return upper_ns_; }
  std::optional<TimeNs> lower_bound_ns() const { return lower_ns_; }

 private:
  TimeNs unwrap(TimeNs drone_ns) const;

  LinkClockParams params_;
  std::optional<TimeNs> upper_ns_, lower_ns_;
  TimeNs last_arrival_ns_ = 0;
  TimeNs last_drone_raw_ns_ = 0, last_drone_unwrapped_ns_ = 0;
  TimeNs last_delay_ns_ = 0;
};

}  // namespace alight::ardrone
