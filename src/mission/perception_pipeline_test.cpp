// The perception thread: results in submission order, lockstep collection, and dropping of the
// oldest frames (never of navdata) when a real-time loop outruns the worker, the worker's priority.
#include "alight/mission/perception_pipeline.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <thread>

#include "alight/camera/camera_model.h"
#include "alight/core/thread_priority.h"

namespace alight {
namespace {

struct Fixture {
  CameraInfo front = *load_camera_info(default_calibration_path(CameraId::kFront));
  CameraInfo bottom = *load_camera_info(default_calibration_path(CameraId::kBottom));
  PadDetector front_det{front, CameraId::kFront};
  PadDetector bottom_det{bottom, CameraId::kBottom};
};

PerceptionJob blank_job(std::uint32_t n, const CameraInfo& cam) {
  PerceptionJob j;
  j.frame.frame_number = n;
  j.frame.t_capture_ns = ms_to_ns(33.0 * n);
  j.frame.camera = CameraId::kFront;
  j.frame.image = cv::Mat(cam.height, cam.width, CV_8UC1, cv::Scalar(128));
  return j;
}

TEST(PerceptionPipeline, LockstepCollectReturnsEverySubmittedFrameInOrder) {
  Fixture fx;
  PerceptionPipeline pipe(fx.front_det, fx.bottom_det, nullptr, {.lockstep = true});
  for (std::uint32_t n = 1; n <= 5; ++n) pipe.submit(blank_job(n, fx.front), ms_to_ns(33.0 * n));
  const auto results = pipe.collect();
  ASSERT_EQ(results.size(), 5u);
  for (std::uint32_t i = 0; i < 5; ++i) {
    EXPECT_EQ(results[i].frame.frame_number, i + 1);
    EXPECT_TRUE(results[i].detect.detections.empty());  // a uniform grey frame has no pad
  }
  EXPECT_TRUE(pipe.collect().empty());
  EXPECT_EQ(pipe.stats().frames_processed, 5);
  EXPECT_EQ(pipe.stats().frames_dropped, 0);
}

TEST(PerceptionPipeline, RealTimeDropsTheOldestWaitingFramesWhenBehind) {
  Fixture fx;
  PerceptionPipeline pipe(fx.front_det, fx.bottom_det, nullptr, {.lockstep = false, .max_waiting_frames = 2});
  // The worker is held inside its first frame until released.
  std::atomic<bool> release{false}, first_started{false};
  pipe.on_result = [&](const PerceptionResult&, const PadDetector&) {
    first_started = true;
    while (!release) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  };
  pipe.submit(blank_job(1, fx.front), 0);
  while (!first_started) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  for (std::uint32_t n = 2; n <= 7; ++n) pipe.submit(blank_job(n, fx.front), 0);
  EXPECT_TRUE(pipe.collect().empty());  // real time: nothing is finished and nothing waits
  release = true;
  std::vector<PerceptionResult> got;
  for (int i = 0; i < 2000 && got.size() < 3; ++i) {
    for (auto& r : pipe.collect()) got.push_back(std::move(r));
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[0].frame.frame_number, 1u);
  EXPECT_EQ(got[1].frame.frame_number, 6u);  // 2-5 were dropped, the newest two kept
  EXPECT_EQ(got[2].frame.frame_number, 7u);
  EXPECT_EQ(pipe.stats().frames_dropped, 4);
}

// GIVEN the default parameters WHEN the worker processes a frame THEN it runs 10 nice levels below
// the thread that made the pipeline (capped at 19), so the control cycle gets the core first.
TEST(PerceptionPipeline, TheWorkerRunsAtALowerPriorityThanTheControlThread) {
  Fixture fx;
  const int control_nice = this_thread_nice();
  std::atomic<int> worker_nice{-100};
  {
    PerceptionPipeline pipe(fx.front_det, fx.bottom_det, nullptr, {.lockstep = true});
    pipe.on_result = [&](const PerceptionResult&, const PadDetector&) { worker_nice = this_thread_nice(); };
    pipe.submit(blank_job(1, fx.front), 0);
    ASSERT_EQ(pipe.collect().size(), 1u);
  }
  EXPECT_EQ(worker_nice.load(), std::min(control_nice + 10, 19));
  EXPECT_EQ(this_thread_nice(), control_nice);  // the caller's own priority is untouched
}

}  // namespace
}  // namespace alight
