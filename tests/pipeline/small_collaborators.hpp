// Small real implementations of FearModule's collaborators for tests: an energy onset detector,
// a Goertzel tone classifier, a colour-blob object detector, a sine-sweep motion source, a
// linear retargeter and a clamping head-turn planner. Each does its job for real, on inputs made
// for it (tones, coloured boards), so a test can check the whole trial logic.
#pragma once
#include <cmath>
#include <deque>
#include <map>
#include <opencv2/imgproc.hpp>

#include "core/pipeline/fear_module.hpp"
#include "core/robot/sim_robot.hpp"

namespace startle::test {

// Onset = block RMS more than `jump_db` above the running floor and above `min_dbfs`. The
// direction is not estimated: the test supplies where it put the source (the DOA is tested
// in core/audio). A clip of `clip_s` starting `preroll_s` before the onset follows.
class EnergyHearing : public pipeline::Hearing {
 public:
  EnergyHearing(double azimuth_deg, double clip_s = 0.4) : azimuth_(azimuth_deg), clip_s_(clip_s) {}
  std::vector<pipeline::HearingEvent> push(double t, const audio::AudioClip& block) override {
    std::vector<pipeline::HearingEvent> out;
    history_.push_back({t, block});
    while (history_.size() > 400) history_.pop_front();
    double e = 0;
    for (float v : block.channels[0]) e += double(v) * v;
    const double db = 10 * std::log10(e / block.frames() + 1e-12);
    if (pending_ && refined_ && !refined_sent_ && t >= pending_->t0_s + refined_->second) {
      pipeline::HearingEvent de;
      de.kind = pipeline::HearingEvent::Kind::Direction;
      de.onset = *pending_;
      de.onset.azimuth_deg = refined_->first;
      out.push_back(de);
      refined_sent_ = true;
    }
    if (pending_) {
      if (t + block.duration_s() >= pending_->t0_s + clip_s_) {
        pipeline::HearingEvent ce;
        ce.kind = pipeline::HearingEvent::Kind::Clip;
        ce.onset = *pending_;
        ce.clip.sample_rate = block.sample_rate;
        ce.clip.channels.assign(block.channel_count(), {});
        for (const auto& [bt, b] : history_)
          if (bt >= pending_->t0_s - 0.05 && bt < pending_->t0_s + clip_s_) {
            ce.clip_start_s = ce.clip.frames() ? ce.clip_start_s : bt;
            for (std::size_t c = 0; c < b.channel_count(); ++c)
              ce.clip.channels[c].insert(ce.clip.channels[c].end(), b.channels[c].begin(), b.channels[c].end());
          }
        out.push_back(std::move(ce));
        pending_.reset();
        refractory_until_ = t + 0.3;
      }
    } else if (t >= refractory_until_ && db > floor_db_ + jump_db_ && db > min_dbfs_) {
      pipeline::LoudSound s;
      s.t0_s = t;
      s.azimuth_deg = azimuth_;
      s.confidence = 0.9;
      s.level_dbfs = db;
      pending_ = s;
      refined_sent_ = false;
      pipeline::HearingEvent ev;
      ev.onset = s;
      out.push_back(ev);
    }
    if (!pending_) floor_db_ = 0.95 * floor_db_ + 0.05 * db;
    return out;
  }
  void set_sensitivity(double s) override { jump_db_ = 30 - 20 * s; }
  void set_azimuth(double a) { azimuth_ = a; }
  // Also send a refined direction (HearingEvent::Kind::Direction) `after_s` after each onset.
  void set_refined_azimuth(double a, double after_s) { refined_ = std::make_pair(a, after_s); }

 private:
  double azimuth_, clip_s_;
  double floor_db_ = -60, jump_db_ = 20, min_dbfs_ = -40, refractory_until_ = 0;
  std::optional<pipeline::LoudSound> pending_;
  std::optional<std::pair<double, double>> refined_;  // azimuth, delay after the onset
  bool refined_sent_ = false;
  std::deque<std::pair<double, audio::AudioClip>> history_;
};

// Tone classifier: Goertzel power at each class's frequency, softmax over dB.
class ToneClassifier : public pipeline::SoundClassifierPort {
 public:
  ToneClassifier(std::vector<std::string> names, std::vector<double> freqs) : names_(std::move(names)), freqs_(std::move(freqs)) {}
  const std::vector<std::string>& class_names() const override { return names_; }
  std::vector<float> classify(const audio::AudioClip& clip) const override {
    const auto x = clip.mono();
    std::vector<double> db;
    for (double f : freqs_) {
      const double w = 2 * M_PI * f / clip.sample_rate, k = 2 * std::cos(w);
      double s1 = 0, s2 = 0;
      for (float v : x) {
        const double s = v + k * s1 - s2;
        s2 = s1;
        s1 = s;
      }
      db.push_back(10 * std::log10(s1 * s1 + s2 * s2 - k * s1 * s2 + 1e-12));
    }
    const double m = *std::max_element(db.begin(), db.end());
    std::vector<float> p;
    double z = 0;
    for (double d : db) z += std::exp((d - m) / 3.0);
    for (double d : db) p.push_back(static_cast<float>(std::exp((d - m) / 3.0) / z));
    return p;
  }

 private:
  std::vector<std::string> names_;
  std::vector<double> freqs_;
};

// Finds saturated red (-> "dog") and blue (-> "human") boards; confidence from how filled the box is.
class ColourDetector : public pipeline::ObjectDetectorPort {
 public:
  std::vector<pipeline::DetectedObject> detect(const cv::Mat& bgr) const override {
    std::vector<pipeline::DetectedObject> out;
    const std::vector<std::tuple<cv::Scalar, cv::Scalar, std::string>> colours = {
        {{0, 0, 150}, {80, 80, 255}, "dog"}, {{150, 0, 0}, {255, 80, 80}, "human"}};
    for (const auto& [lo, hi, object] : colours) {
      cv::Mat mask;
      cv::inRange(bgr, lo, hi, mask);
      std::vector<std::vector<cv::Point>> contours;
      cv::findContours(mask, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
      for (const auto& c : contours) {
        const cv::Rect r = cv::boundingRect(c);
        if (r.area() < 100) continue;
        const double fill = cv::contourArea(c) / r.area();
        out.push_back({object == "dog" ? "red_board" : "blue_board", object, static_cast<float>(0.5 + 0.45 * fill),
                       cv::Rect2f(r)});
      }
    }
    return out;
  }
};

// Raises both wrists along a sine over one second: a real (if simple) human motion.
class SweepMotion : public pipeline::MotionPort {
 public:
  std::vector<std::string> fear_classes() const override { return {"flinch", "cover"}; }
  pipeline::HumanMotion sample(const std::string& fear_class, std::uint64_t seed) const override {
    pipeline::HumanMotion m;
    m.fear_class = fear_class;
    m.seed = seed;
    m.fps = 20;
    const double amp = 0.1 + 0.05 * static_cast<double>(seed % 5);
    for (int k = 0; k < 20; ++k) {
      const double u = std::sin(M_PI * k / 19.0) * amp;
      m.frames.push_back({0.15, 0, 0, 0.15, 0.25 - u, 0, 0.15, 0.5 - 2 * u, -u,
                          -0.15, 0, 0, -0.15, 0.25 - u, 0, -0.15, 0.5 - 2 * u, -u});
    }
    return m;
  }
};

// Shoulder pitch from the wrist height below the shoulder (a 1-DOF retargeting per arm).
class LinearRetarget : public pipeline::RetargetPort {
 public:
  robot::JointTrajectory retarget(const pipeline::HumanMotion& m) const override {
    robot::JointTrajectory t;
    t.joint_names = {"LShoulderPitch", "RShoulderPitch"};
    for (std::size_t k = 0; k < m.frames.size(); ++k) {
      const auto& f = m.frames[k];
      t.times_s.push_back(0.2 + static_cast<double>(k) / m.fps);
      t.angles.push_back({std::atan2(f[7] - f[1], 0.5) * 2, std::atan2(f[16] - f[10], 0.5) * 2});
    }
    return t;
  }
};

// Head yaw to the azimuth within ±115°, the body turns for the rest; views at θ, θ∓15°.
class ClampPlanner : public pipeline::TurnPlannerPort {
 public:
  pipeline::TurnPlan plan(double az) const override {
    auto pose = [](double a) {
      robot::TurnTarget t;
      const double lim = 115.0;
      const double body = std::fabs(a) > lim ? (a > 0 ? a - lim : a + lim) : 0.0;
      t.body_yaw_rad = body * M_PI / 180;
      t.head_yaw_rad = (a - body) * M_PI / 180;
      return t;
    };
    pipeline::TurnPlan p;
    p.target = pose(az);
    p.view_azimuths_deg = {az, az - 15, az + 15};
    for (int i = 0; i < 3; ++i) p.views[static_cast<std::size_t>(i)] = pose(p.view_azimuths_deg[static_cast<std::size_t>(i)]);
    // Keep the body where the first view put it so views only move the head.
    for (auto& v : p.views) {
      const double total = v.body_yaw_rad + v.head_yaw_rad;
      v.body_yaw_rad = p.target.body_yaw_rad;
      v.head_yaw_rad = total - v.body_yaw_rad;
    }
    return p;
  }
};

// A renderer that puts the same signal on all four microphones, attenuated by distance.
inline robot::SoundRenderer flat_renderer() {
  return [](const std::vector<float>& mono, int sr, const robot::SoundPlacement& p) {
    audio::AudioClip c;
    c.sample_rate = sr;
    std::vector<float> x(mono);
    for (auto& v : x) v *= static_cast<float>(1.0 / std::max(1.0, p.distance_m));
    c.channels.assign(4, x);
    return c;
  };
}

inline std::vector<float> tone(double freq, double seconds, int sr = 16000, double amp = 0.5) {
  std::vector<float> x(static_cast<std::size_t>(seconds * sr));
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = static_cast<float>(amp * std::sin(2 * M_PI * freq * i / sr));
  return x;
}

}  // namespace startle::test
