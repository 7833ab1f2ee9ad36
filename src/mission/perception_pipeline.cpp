#include "alight/mission/perception_pipeline.h"

#include <algorithm>
#include <chrono>

#include "alight/core/thread_priority.h"

namespace alight {

PerceptionPipeline::PerceptionPipeline(PadDetector& front, PadDetector& bottom, slam::MonocularSlam* slam,
                                       PerceptionPipelineParams params)
    : front_(front), bottom_(bottom), slam_(slam), params_(params) {
  const int control_nice = this_thread_nice();
  thread_ = std::thread([this, control_nice] {
    if (params_.worker_nice_increment > 0)
      set_this_thread_nice(std::min(control_nice + params_.worker_nice_increment, 19));
    worker();
  });
}

PerceptionPipeline::~PerceptionPipeline() {
  {
    std::lock_guard lock(mu_);
    stop_ = true;
  }
  work_cv_.notify_all();
  thread_.join();
}

void PerceptionPipeline::submit_navdata(const std::vector<NavdataMessage>& navdata) {
  if (!slam_ || navdata.empty()) return;
  {
    std::lock_guard lock(mu_);
    queue_.push_back({navdata, std::nullopt, 0});
  }
  work_cv_.notify_one();
}

void PerceptionPipeline::submit(PerceptionJob job, TimeNs t_now_ns) {
  {
    std::lock_guard lock(mu_);
    queue_.push_back({{}, std::move(job), t_now_ns});
    if (!params_.lockstep) {
      // Real time: drop the oldest waiting frames beyond the limit (navdata stays: the SLAM's
      // motion priors need all of it).
      int frames = 0;
      for (const auto& w : queue_) frames += w.job ? 1 : 0;
      for (auto it = queue_.begin(); frames > params_.max_waiting_frames && it != queue_.end();) {
        if (it->job) {
          it = queue_.erase(it);
          --frames;
          ++stats_.frames_dropped;
        } else {
          ++it;
        }
      }
    }
  }
  work_cv_.notify_one();
}

std::vector<PerceptionResult> PerceptionPipeline::collect() {
  std::unique_lock lock(mu_);
  if (params_.lockstep) idle_cv_.wait(lock, [&] { return queue_.empty() && !busy_; });
  std::vector<PerceptionResult> out;
  out.swap(done_);
  return out;
}

PerceptionStats PerceptionPipeline::stats() const {
  std::lock_guard lock(mu_);
  return stats_;
}

void PerceptionPipeline::worker() {
  using Clock = std::chrono::steady_clock;
  while (true) {
    Work w;
    {
      std::unique_lock lock(mu_);
      busy_ = false;
      if (queue_.empty()) idle_cv_.notify_all();
      work_cv_.wait(lock, [&] { return stop_ || !queue_.empty(); });
      if (stop_) return;
      w = std::move(queue_.front());
      queue_.pop_front();
      busy_ = true;
    }
    if (!w.job) {
      for (const auto& m : w.navdata) slam_->add_navdata(m);
      continue;
    }
    const auto t0 = Clock::now();
    PerceptionResult r;
    r.t_submitted_ns = w.t_submitted_ns;
    r.mission_state = w.job->mission_state;
    const VideoFrame& f = w.job->frame;
    if (slam_ && f.camera == CameraId::kFront && w.job->prior_T_odom_body)
      r.slam = slam_->track(f, *w.job->prior_T_odom_body);
    PadDetector& det = f.camera == CameraId::kFront ? front_ : bottom_;
    DetectContext ctx;
    ctx.attitude = w.job->attitude_at_capture;
    r.detect = det.detect(f.image, ctx);
    // The SLAM's scale from the pad's metric size (same frame: no synchronisation error).
    if (r.slam && !r.detect.detections.empty())
      slam_->add_landpad_observation(f.t_capture_ns, r.detect.detections.front().center_cam_m);
    r.processing_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    r.frame = std::move(w.job->frame);
    if (on_result) on_result(r, det);
    std::lock_guard lock(mu_);
    ++stats_.frames_processed;
    stats_.processing_ms.push_back(r.processing_ms);
    stats_.processing_ms_max = std::max(stats_.processing_ms_max, r.processing_ms);
    done_.push_back(std::move(r));
  }
}

}  // namespace alight
