// One seed of `alight eval emulator`, end to end on loopback: the in-process landing and the
// same flight through the AR.Drone protocol (emulator + driver + mission, in real time, ~40 s).
// Labelled "realtime" in CTest (`ctest -LE realtime` leaves it out). The protocol plumbing is
// always checked; the emulator's landing on the pad only when it kept real time (see below).
#include "alight/ardrone_sim/eval_emulator.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <random>

namespace alight::ardrone {
namespace {

TEST(EvalEmulatorRealTime, OneSeedLandsOnThePadInProcessAndThroughTheProtocol) {
  // GIVEN the paper set-up in the room, seed 1, a clean link (no loss, no extra latency) on a
  // port range of its own (other tests may run beside this one).
  auto world = load_sim_world("room", true);
  ASSERT_TRUE(world.ok()) << world.error();
  const SimLandingConfig base = paper_setup(world->scene, world->front, world->bottom, 1);
  EvalEmulatorParams p;
  p.runs = 1;
  p.seed = 1;
  p.envelope = Envelope::kPaper;
  std::mt19937 rng(static_cast<unsigned>(::getpid()) ^
                   static_cast<unsigned>(std::chrono::steady_clock::now().time_since_epoch().count()));
  p.link.port_base = 30000 + 10 * std::uniform_int_distribution<int>(0, 2000)(rng);
  ASSERT_EQ(p.validate(), "");

  // WHEN both paths fly it
  const EvalEmulatorSummary s = eval_emulator(base, p);

  // THEN the in-process flight lands on the pad, and the emulator flight really went through
  // the protocol: navdata and video both ways, a take-off and a touchdown without a motor cut.
  ASSERT_EQ(s.per_run.size(), 1u);
  const EvalEmulatorRun& run = s.per_run[0];
  ASSERT_EQ(run.emulator_error, "");
  const SimLandingResult& a = run.in_process.result;
  const EmulatorLandingResult& b = run.emulator;
  EXPECT_TRUE(a.on_pad) << "in process: error " << a.final_error_m << " m, " << a.abort_reason;
  EXPECT_EQ(s.in_process.success_rate, a.on_pad ? 1.0 : 0.0);
  EXPECT_GT(b.navdata_accepted, 100u);
  EXPECT_GT(b.frames_delivered, 30u);
  EXPECT_EQ(b.navdata_dropped, 0u);
  EXPECT_TRUE(b.touched_down) << "the emulated drone never took off and touched down again";
  EXPECT_FALSE(b.emergency);
  EXPECT_TRUE(b.landed || b.aborted) << "the mission neither landed nor aborted";

  // ... and, when the emulator kept real time, it lands on the pad too. On an overloaded machine
  // the emulator's simulation falls behind the clock (the drone's clock then runs slow, which no
  // real drone does) and the mission fails for that reason: measured, not asserted.
  if (b.max_lag_ms > p.real_time_lag_limit_ms)
    GTEST_SKIP() << "the emulator fell " << b.max_lag_ms
                 << " ms behind real time (machine overloaded); landing not judged";
  EXPECT_TRUE(b.on_pad) << "emulator: touchdown error " << b.touchdown_error_m << " m, "
                        << b.abort_reason;
  EXPECT_FALSE(b.aborted) << b.abort_reason;
  EXPECT_GE(b.landing_error_m, 0.0);
  EXPECT_LT(b.landing_error_m, world->scene->pad->radius_m);
  EXPECT_EQ(s.emulator.success_rate, b.on_pad ? 1.0 : 0.0);
}

}  // namespace
}  // namespace alight::ardrone
