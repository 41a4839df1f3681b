// A completed trial written straight into a Store — the events a FearModule publishes, three
// view images, a captured clip and a speech WAV — with known times, for the video tests.
#pragma once
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <random>

#include "core/audio/audio_io.hpp"
#include "core/store/store.hpp"

namespace startle::test {

struct SyntheticTrial {
  std::string id = "trial-synth";
  double t0_robot = 100.0;     // robot clock of the onset
  double duration_s = 3.2;     // trial_done time
  double clip_start_t = -0.3;  // captured clip: pre-roll before the onset
  double verdict_t = 1.6;
  double speech_t = 2.9, speech_duration_s = 1.0;  // blocking say(): started at 1.9
  int rate = 16000;
  std::vector<float> clip, speech;  // what was stored
};

inline std::vector<float> noise_burst(std::size_t n, std::uint32_t seed, float amplitude) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> g(0.0f, amplitude);
  std::vector<float> x(n);
  for (auto& v : x) v = std::clamp(g(rng), -0.95f, 0.95f);
  return x;
}

// `with_views` false: the frames' images are missing (a trial without media).
inline SyntheticTrial write_synthetic_trial(store::Store& store, bool with_views = true, bool with_clip = true,
                                            const std::string& id = "trial-synth", const std::string& scenario = "") {
  using nlohmann::json;
  SyntheticTrial s;
  s.id = id;
  store.begin_trial(s.id, "", "", 1.7e9, {});
  std::int64_t seq = 1;
  auto ev = [&](const std::string& type, double t, const json& data) { store.record_event(s.id, seq++, type, t, data); };
  ev("trial_started", 0.01, {{"scenario", scenario}, {"source", "trigger"}, {"seed", 1}, {"robot", "sim"}});
  ev("loud_sound", 0.0, {{"t0_s", s.t0_robot}, {"azimuth_deg", 40.0}, {"world_azimuth_deg", 40.0}, {"ignored", false}});
  // The head turns from 0 to 40 deg over the first 0.5 s, then looks at 40, 25, 55.
  const double yaws[] = {0, 10, 20, 30, 40, 40, 25, 25, 55, 55};
  for (int k = 0; k < 10; ++k)
    ev("joints", 0.125 * k, {{"t_s", s.t0_robot + 0.125 * k},
                             {"angles", {{"HeadYaw", yaws[k] * M_PI / 180}, {"BodyYaw", 0.0},
                                         {"LShoulderPitch", 1.4 - 0.1 * k}, {"RShoulderPitch", 1.4 - 0.05 * k},
                                         {"LElbowRoll", -0.5}, {"RElbowRoll", 0.5}}}});
  const double view_t[3] = {0.6, 0.85, 1.1}, view_yaw[3] = {40, 25, 55};
  for (int v = 0; v < 3; ++v) {
    ev("frame", view_t[v] + 0.01, {{"view", v}, {"head_yaw_deg", view_yaw[v]}, {"body_yaw_deg", 0.0}, {"width", 320},
                                   {"height", 240}, {"t_s", s.t0_robot + view_t[v]}});
    if (with_views) {
      cv::Mat img(240, 320, CV_8UC3, cv::Scalar(60 * v, 120, 200 - 60 * v));
      cv::circle(img, {160, 120}, 40, cv::Scalar(255, 255, 255), cv::FILLED);
      std::vector<std::uint8_t> jpg;
      cv::imencode(".jpg", img, jpg);
      store.add_media(s.id, "view" + std::to_string(v) + ".jpg", "image", "image/jpeg", std::string(jpg.begin(), jpg.end()));
    }
  }
  for (int v = 0; v < 3; ++v)
    ev("detections", 1.2 + 0.05 * v,
       {{"view", v}, {"width", 320}, {"height", 240},
        {"boxes", json::array({{{"label", "dog"}, {"object", "dog"}, {"confidence", 0.8}, {"box", {120, 80, 80, 80}}}})}});
  ev("sound_classes", 1.3, {{"classes", json::array({{{"name", "dog_bark"}, {"p", 0.9}}})},
                            {"clip_start_s", s.t0_robot + s.clip_start_t}, {"clip_duration_s", 2.0}});
  ev("motion_planned", 0.3, {{"fear_class", "cover_face"}});
  ev("verdict", s.verdict_t, {{"verdict", "dog"}, {"object", "dog"}, {"instance", "dog"}, {"sentence", "I heard the dog"}});

  s.clip = noise_burst(static_cast<std::size_t>(2.0 * s.rate), 7, 0.25f);
  // Quiet pre-roll, as a real capture has.
  for (std::size_t i = 0; i < static_cast<std::size_t>(0.3 * s.rate); ++i) s.clip[i] *= 0.02f;
  s.speech = noise_burst(static_cast<std::size_t>(s.speech_duration_s * s.rate), 11, 0.2f);
  audio::AudioClip speech_clip{s.rate, {s.speech}};
  store.add_media(s.id, "speech.wav", "speech", "audio/wav", audio::encode_wav(speech_clip, audio::SampleFormat::float32));
  if (with_clip) {
    audio::AudioClip clip{s.rate, {s.clip, s.clip, s.clip, s.clip}};  // 4 mics
    store.add_media(s.id, "clip.wav", "clip", "audio/wav", audio::encode_wav(clip, audio::SampleFormat::float32));
  }
  ev("speech", s.speech_t, {{"text", "I heard the dog"}, {"wav", ""}, {"duration_s", s.speech_duration_s}});
  ev("timings", s.duration_s, {{"total_ms", s.duration_s * 1000}});
  ev("trial_done", s.duration_s, {{"verdict", "dog"}, {"sentence", "I heard the dog"}});
  store.finish_trial(s.id, store::kDone, "", 1.7e9 + s.duration_s);
  return s;
}

// The lag (in samples, within ±max_lag) at which `track` best matches `ref`, by direct
// normalised cross-correlation: track[lag + i] ~ ref[i].
inline long best_lag(const std::vector<float>& track, const std::vector<float>& ref, long centre, long max_lag) {
  long best = 0;
  double best_c = -1e300;
  for (long lag = centre - max_lag; lag <= centre + max_lag; ++lag) {
    double c = 0, e = 1e-12;
    for (std::size_t i = 0; i < ref.size(); ++i) {
      const long k = lag + static_cast<long>(i);
      if (k < 0 || k >= static_cast<long>(track.size())) continue;
      c += double(track[static_cast<std::size_t>(k)]) * ref[i];
      e += double(track[static_cast<std::size_t>(k)]) * track[static_cast<std::size_t>(k)];
    }
    c /= std::sqrt(e);
    if (c > best_c) {
      best_c = c;
      best = lag;
    }
  }
  return best;
}

}  // namespace startle::test
