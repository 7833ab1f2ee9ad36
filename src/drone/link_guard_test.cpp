// The link guard: forwards everything, ends the run after a long loss, reports an interrupt.
#include "alight/drone/link_guard.h"

#include <gtest/gtest.h>

namespace alight {
namespace {

/// A drone whose link is up or down at will; its clock advances by what spin() is asked.
class FakeDrone final : public Drone {
 public:
  bool link_up = true;
  int takeoffs = 0, lands = 0;
  CameraId camera = CameraId::kFront;
  TimeNs now_ns() const override { return t_; }
  void set_command(const DroneCommand&) override {}
  void takeoff() override { ++takeoffs; }
  void land() override { ++lands; }
  void emergency() override {}
  void select_camera(CameraId id) override { camera = id; }
  CameraId selected_camera() const override { return camera; }
  DroneInputs spin(TimeNs dt_ns) override {
    t_ += dt_ns;
    DroneInputs in;
    in.link_lost = !link_up;
    if (!link_up) in.link_error = "no navdata";
    return in;
  }

 private:
  TimeNs t_ = 0;
};

constexpr TimeNs kCycle = 30 * kNsPerMs;

TEST(LinkGuard, ForwardsAndGivesUpOnlyAfterALongLoss) {
  FakeDrone d;
  LinkGuard g(d, 1 * kNsPerSecond);
  g.takeoff();
  g.select_camera(CameraId::kBottom);
  EXPECT_EQ(d.takeoffs, 1);
  EXPECT_EQ(g.selected_camera(), CameraId::kBottom);
  d.link_up = false;
  for (int i = 0; i < 30; ++i) EXPECT_TRUE(g.spin(kCycle).link_lost);  // 0.9 s: still flying
  d.link_up = true;                                                    // the link comes back
  EXPECT_FALSE(g.spin(kCycle).link_lost);
  d.link_up = false;
  for (int i = 0; i < 30; ++i) g.spin(kCycle);  // the count restarted
  try {
    for (int i = 0; i < 10; ++i) g.spin(kCycle);
    FAIL() << "no LinkGone after 1.2 s without a link";
  } catch (const LinkGone& gone) {
    EXPECT_EQ(gone.why, "no navdata");
  }
}

TEST(LinkGuard, AnInterruptIsReportedAsALostLink) {
  FakeDrone d;
  std::atomic<bool> interrupted{false};
  LinkGuard g(d, 5 * kNsPerSecond, &interrupted);
  EXPECT_FALSE(g.spin(kCycle).link_lost);
  interrupted = true;
  const DroneInputs in = g.spin(kCycle);
  EXPECT_TRUE(in.link_lost);
  EXPECT_NE(in.link_error.find("interrupted"), std::string::npos);
}

}  // namespace
}  // namespace alight
