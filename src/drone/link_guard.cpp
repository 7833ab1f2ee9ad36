#include "alight/drone/link_guard.h"

namespace alight {

DroneInputs LinkGuard::spin(TimeNs dt_ns) {
  DroneInputs in = d_.spin(dt_ns);
  if (!in.link_lost) {
    lost_since_ns_ = -1;
  } else if (lost_since_ns_ < 0) {
    lost_since_ns_ = d_.now_ns();
  } else if (d_.now_ns() - lost_since_ns_ > give_up_ns_) {
    throw LinkGone{in.link_error};
  }
  if (interrupted_ != nullptr && interrupted_->load() && !in.link_lost) {
    in.link_lost = true;
    in.link_error = "interrupted (Ctrl-C)";
  }
  return in;
}

}  // namespace alight
