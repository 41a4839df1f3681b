// The product's fear module: the real collaborators (SoundWatcher, the shipped sound
// classifier, detector and motion networks, the NAO retargeter and head-turn planner) wired to
// the configured robot, built from a validated config. Header-only on purpose: it ties models/
// into core/pipeline, and models/ links after core/ (the executable and tests include this).
#pragma once
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/audio/audio_error.hpp"
#include "core/audio/audio_io.hpp"
#include "core/audio/audio_settings.hpp"
#include "core/audio/mic_array.hpp"
#include "core/audio/mic_array_simulator.hpp"
#include "core/audio/sound_watcher.hpp"
#include "core/config/config_loader.hpp"
#include "core/kinematics/arm_retargeter.hpp"
#include "core/kinematics/head_turn.hpp"
#include "core/kinematics/kinematics_config.hpp"
#include "core/kinematics/nao_model.hpp"
#include "core/pipeline/fear_module.hpp"
#include "core/pipeline/scenario.hpp"
#include "core/robot/naoqi_robot.hpp"
#include "core/robot/sim_robot.hpp"
#include "models/detector/detector.hpp"
#include "models/detector/detector_spec.hpp"
#include "models/motion/motion_generator.hpp"
#include "models/sound/sound_classifier.hpp"

namespace startle::pipeline {

namespace product {

class WatcherHearing : public Hearing {
 public:
  WatcherHearing(const audio::WatcherConfig& c, const audio::MicArray& m) : watcher_(c, m) {}
  std::vector<HearingEvent> push(double t, const audio::AudioClip& block) override {
    std::vector<HearingEvent> out;
    for (auto& ev : watcher_.push(t, block)) {
      HearingEvent h;
      if (auto* ls = std::get_if<audio::LoudSound>(&ev)) {
        h.kind = HearingEvent::Kind::LoudSound;
        h.onset = {ls->t0_s, ls->azimuth_deg, ls->elevation_deg, ls->confidence, ls->level_dbfs};
      } else {
        auto& cc = std::get<audio::CapturedClip>(ev);
        h.kind = HearingEvent::Kind::Clip;
        h.onset.t0_s = cc.t0_s;
        h.onset.azimuth_deg = cc.azimuth_deg;
        h.onset.elevation_deg = cc.elevation_deg;
        h.onset.confidence = cc.confidence;
        h.clip_start_s = cc.clip_start_s;
        h.clip = std::move(cc.clip);
      }
      out.push_back(std::move(h));
    }
    return out;
  }
  void set_sensitivity(double s) override { watcher_.set_sensitivity(s); }

 private:
  audio::SoundWatcher watcher_;
};

class Classifier : public SoundClassifierPort {
 public:
  explicit Classifier(std::unique_ptr<sound::SoundClassifier> c) : c_(std::move(c)) {}
  const std::vector<std::string>& class_names() const override { return c_->class_names(); }
  std::vector<float> classify(const audio::AudioClip& clip) const override { return c_->classify(clip); }

 private:
  std::unique_ptr<sound::SoundClassifier> c_;
};

class ObjectDetector : public ObjectDetectorPort {
 public:
  explicit ObjectDetector(std::unique_ptr<detector::Detector> d) : d_(std::move(d)) {}
  std::vector<DetectedObject> detect(const cv::Mat& bgr) const override {
    std::vector<DetectedObject> out;
    for (const auto& d : d_->detect(bgr)) out.push_back({d.label, d.object, d.confidence, d.box});
    return out;
  }

 private:
  std::unique_ptr<detector::Detector> d_;
};

class Motion : public MotionPort {
 public:
  Motion(motion::MotionGenerator g, motion::SampleOptions options) : g_(std::move(g)), options_(options) {}
  std::vector<std::string> fear_classes() const override { return g_.fear_classes(); }
  HumanMotion sample(const std::string& fear_class, std::uint64_t seed) const override {
    const auto s = g_.sample(fear_class, seed, options_);
    HumanMotion m;
    m.fear_class = s.fear_class;
    m.seed = s.seed;
    m.fps = s.fps;
    for (const auto& f : s.frames) {
      HumanArmPoints p{};
      const Eigen::Vector3d* pts[6] = {&f.l_shoulder, &f.l_elbow, &f.l_wrist, &f.r_shoulder, &f.r_elbow, &f.r_wrist};
      for (int i = 0; i < 6; ++i)
        for (int k = 0; k < 3; ++k) p[static_cast<std::size_t>(3 * i + k)] = (*pts[i])[k];
      m.frames.push_back(p);
    }
    return m;
  }

 private:
  motion::MotionGenerator g_;
  motion::SampleOptions options_;
};

class Retarget : public RetargetPort {
 public:
  Retarget(kinematics::NaoModel model, kinematics::RetargetParams params, double control_period_s, double lead_in_s)
      : model_(std::move(model)), r_(model_, params), period_(control_period_s), lead_in_(lead_in_s) {}
  robot::JointTrajectory retarget(const HumanMotion& m) const override {
    std::vector<kinematics::HumanArmFrame> frames;
    for (const auto& p : m.frames) {
      auto v = [&](int i) { return Eigen::Vector3d(p[3 * i], p[3 * i + 1], p[3 * i + 2]); };
      frames.push_back({v(0), v(1), v(2), v(3), v(4), v(5)});
    }
    const auto tt = r_.retarget(frames, m.fps, period_);
    robot::JointTrajectory t;
    t.joint_names = tt.joint_names;
    t.angles = tt.angles;
    for (double s : tt.times_s) t.times_s.push_back(s - tt.times_s.front() + lead_in_);
    return t;
  }

 private:
  kinematics::NaoModel model_;
  kinematics::ArmRetargeter r_;
  double period_, lead_in_;
};

class HeadTurn : public TurnPlannerPort {
 public:
  HeadTurn(kinematics::NaoModel model, kinematics::HeadTurnParams params) : model_(std::move(model)), params_(params) {}
  TurnPlan plan(double azimuth_deg) const override {
    const auto h = kinematics::plan_head_turn(model_, azimuth_deg, params_);
    TurnPlan p;
    p.target = {h.head_yaw_rad, h.head_pitch_rad, h.body_turn_rad};
    for (std::size_t i = 0; i < 3; ++i) {
      p.view_azimuths_deg[i] = h.capture_azimuths_deg[i];
      p.views[i] = {h.capture_head_yaws_rad[i], h.capture_head_pitches_rad[i], h.body_turn_rad};
    }
    return p;
  }

 private:
  kinematics::NaoModel model_;
  kinematics::HeadTurnParams params_;
};

}  // namespace product


// The running product: robot + FearModule + scenario library.
class FearPipeline {
 public:
  FearModule& fear() { return *fear_; }
  robot::Robot& robot() { return *robot_; }
  std::shared_ptr<robot::SimRobot> sim() const { return sim_; }  // null on NAO
  std::shared_ptr<robot::NaoqiRobot> naoqi() const { return naoqi_; }  // null in simulation
  const std::filesystem::path& scenario_dir() const { return scenario_dir_; }
  std::vector<Scenario> scenarios() const { return load_scenarios(scenario_dir_); }

  const std::vector<std::string>& fear_classes() const { return fear_classes_; }
  const std::vector<std::string>& sound_classes() const { return sound_classes_; }
  // The scene objects the detector can report: its class map's targets for the model's classes.
  const std::vector<std::string>& detector_objects() const { return detector_objects_; }

  // Puts the scenario's photos and room around the simulated robot and resets its pose.
  void set_scene(const Scenario& s) {
    if (!sim_) throw std::logic_error("scenarios need the simulated robot (robot.kind = sim)");
    robot::SceneCameraSpec scene = scene_base_;
    scene.objects = s.objects;
    sim_->set_scene(std::move(scene));
    sim_->set_noise_dbfs(s.noise_dbfs);
    sim_->reset_pose();
  }

  // Sets the simulated scene and room, plays the scenario's sound; returns the trial id.
  std::string start_scenario(const Scenario& s, std::uint64_t seed) {
    set_scene(s);
    const auto clip = audio::read_audio_resampled(s.sound_file, sim_->params().sample_rate, true);
    SoundEmission e;
    e.sample_rate = clip.sample_rate;
    e.mono = clip.channels.at(0);
    const auto max_frames = static_cast<std::size_t>(s.max_seconds * clip.sample_rate);
    if (e.mono.size() > max_frames) e.mono.resize(max_frames);
    const float gain = static_cast<float>(std::pow(10.0, s.gain_db / 20.0));
    for (auto& v : e.mono) v *= gain;
    e.azimuth_deg = s.azimuth_deg;
    e.elevation_deg = s.elevation_deg;
    e.distance_m = s.distance_m;
    e.rt60_s = s.rt60_s;
    return fear_->start_scenario(s.name, e, seed, s.expected_verdict);
  }

  // An operator trigger: the clip (any rate and channel count; cut to max_seconds) from that
  // direction — played into the simulated room (in `scene`'s photos and room when given), or on
  // NAO straight into a trial with that onset. Returns the trial id.
  std::string trigger(const audio::AudioClip& clip, double azimuth_deg, double elevation_deg, const Scenario* scene,
                      std::uint64_t seed, double max_seconds = 4) {
    audio::check_clip(clip, "trigger sound");
    if (clip.frames() == 0) throw audio::AudioError("trigger sound: the clip is empty");
    if (!sim_) return fear_->trigger(clip, azimuth_deg, seed);
    if (!std::isfinite(azimuth_deg) || !std::isfinite(elevation_deg))
      throw std::invalid_argument("trigger direction must be finite");
    if (scene) set_scene(*scene);
    const int rate = sim_->params().sample_rate;
    const auto mono = clip.sample_rate == rate ? clip.mono() : audio::resample(clip, rate).mono();
    SoundEmission e;
    e.sample_rate = rate;
    e.mono = mono;
    const auto max_frames = static_cast<std::size_t>(max_seconds * rate);
    if (e.mono.size() > max_frames) e.mono.resize(max_frames);
    e.azimuth_deg = azimuth_deg;
    e.elevation_deg = elevation_deg;
    if (scene) {
      e.distance_m = scene->distance_m;
      e.rt60_s = scene->rt60_s;
    }
    return fear_->start_scenario("", e, seed);  // a trigger (the scene is only the backdrop)
  }
  std::string start_scenario(const std::string& name, std::uint64_t seed) {
    return start_scenario(find_scenario(scenario_dir_, name), seed);
  }

 private:
  friend std::unique_ptr<FearPipeline> build_fear_module(const config::Config& cfg, EventBus& bus);
  std::shared_ptr<robot::Robot> robot_;
  std::shared_ptr<robot::SimRobot> sim_;
  std::shared_ptr<robot::NaoqiRobot> naoqi_;
  std::unique_ptr<FearModule> fear_;
  robot::SceneCameraSpec scene_base_;
  std::filesystem::path scenario_dir_;
  std::vector<std::string> fear_classes_, sound_classes_, detector_objects_;
};

// Builds robot + models + FearModule from a validated config. Every section the trial depends on
// is read here, and only here: audio (watcher, microphones, sample rate), kinematics (NAO model,
// retargeting, head turn and views), detector, sound, motion, fusion, pipeline, robot, sim and
// scenarios. The module is started (listening) but not armed.
inline std::unique_ptr<FearPipeline> build_fear_module(const config::Config& cfg, EventBus& bus) {
  auto out = std::make_unique<FearPipeline>();
  const auto& pc = cfg.at("pipeline");
  const auto& sc = cfg.at("sim");
  const auto& fc = cfg.at("fusion");
  out->scenario_dir_ = cfg.at("scenarios.dir").get<std::string>();

  const audio::AudioSettings hearing = audio::audio_settings_from_json(cfg.at("audio"));
  const kinematics::KinematicsSettings kin = kinematics::kinematics_settings_from_config(cfg);
  const kinematics::NaoModel& model = kin.model;
  const auto mics = hearing.mics;
  const int sample_rate = hearing.watcher.sample_rate;
  const std::string detector_model = cfg.at("detector.model").get<std::string>();

  SoundEmitter emitter;
  if (cfg.at("robot.kind").get<std::string>() == "naoqi") {
    robot::NaoqiParams np;
    const auto& n = cfg.at("robot.naoqi");
    np.bind = n["bind"].get<std::string>();
    np.port = static_cast<unsigned short>(n["port"].get<int>());
    np.command_timeout_s = n["command_timeout_s"].get<double>();
    np.sample_rate = sample_rate;
    out->naoqi_ = std::make_shared<robot::NaoqiRobot>(np);
    out->robot_ = out->naoqi_;
  } else {
    robot::SimRobotParams rp;
    rp.speed = sc["speed"].get<double>();
    rp.sample_rate = sample_rate;
    rp.block_frames = static_cast<int>(std::lround(sc["block_ms"].get<double>() * sample_rate / 1000.0));
    rp.noise_dbfs = sc["noise_dbfs"].get<double>();
    rp.capture_delay_s = sc["capture_delay_s"].get<double>();
    rp.motion_start_delay_s = sc["motion_start_delay_s"].get<double>();
    rp.speech_blocks = sc["speech_blocks"].get<bool>();
    rp.speech_dir = sc["speech_dir"].get<std::string>();
    rp.espeak.voice = sc["voice"].get<std::string>();
    rp.seed = pc["seed"].get<std::uint64_t>();
    const auto& cam = sc["camera"];
    out->scene_base_.camera = {cam["width"].get<int>(), cam["height"].get<int>(), cam["hfov_deg"].get<double>(),
                               cam["vfov_deg"].get<double>(), cam["height_m"].get<double>()};
    auto renderer = [mics](const std::vector<float>& mono, int sr, const robot::SoundPlacement& p) {
      audio::RenderOptions o;
      o.azimuth_deg = p.azimuth_deg;
      o.elevation_deg = p.elevation_deg;
      o.distance_m = p.distance_m;
      o.rt60_s = p.rt60_s;
      o.seed = p.seed;
      return audio::render_from_direction(mono, sr, mics, o);
    };
    out->sim_ = std::make_shared<robot::SimRobot>(rp, out->scene_base_, renderer);
    out->robot_ = out->sim_;
    auto sim = out->sim_;
    emitter = [sim](const SoundEmission& e, std::uint64_t seed) {
      // A scenario or trigger places its sound in the room (0° = where the robot faced at reset),
      // the renderer places it relative to the head: after a trial the head stays turned, so the
      // next sound is rendered from where it is in the room as seen from the head now. (Without
      // this, a trigger at 30° after a turn to 40° was rendered 30° off the new gaze.)
      const auto pose = sim->state().angles;
      auto angle = [&](const char* joint) {
        const auto it = pose.find(joint);
        return it == pose.end() ? 0.0 : it->second;
      };
      constexpr double deg = M_PI / 180.0;
      const Eigen::Vector3d room(std::cos(e.elevation_deg * deg) * std::cos(e.azimuth_deg * deg),
                                 std::cos(e.elevation_deg * deg) * std::sin(e.azimuth_deg * deg),
                                 std::sin(e.elevation_deg * deg));
      // Head = body yaw, then head yaw (both about z), then head pitch (about y, positive down).
      const Eigen::Matrix3d head_in_room = (Eigen::AngleAxisd(angle("BodyYaw") + angle("HeadYaw"), Eigen::Vector3d::UnitZ()) *
                                            Eigen::AngleAxisd(angle("HeadPitch"), Eigen::Vector3d::UnitY()))
                                               .toRotationMatrix();
      const Eigen::Vector3d in_head = head_in_room.transpose() * room;
      robot::SoundPlacement p;
      p.azimuth_deg = std::atan2(in_head.y(), in_head.x()) / deg;
      p.elevation_deg = std::asin(std::clamp(in_head.z(), -1.0, 1.0)) / deg;
      p.distance_m = e.distance_m;
      p.rt60_s = e.rt60_s;
      p.seed = seed;
      return sim->emit_sound(e.mono, e.sample_rate, p, 0.2);
    };
  }

  Collaborators c;
  c.hearing = std::make_unique<product::WatcherHearing>(hearing.watcher, mics);
  c.classifier = std::make_shared<product::Classifier>(sound::load_sound_classifier(cfg.at("sound.model").get<std::string>()));
  c.detector = std::make_shared<product::ObjectDetector>(detector::load_detector(detector_model));
  out->sound_classes_ = c.classifier->class_names();
  out->detector_objects_ = detector::reportable_objects(detector::load_detector_spec(detector_model));
  motion::SampleOptions sampling;
  sampling.temperature = cfg.at("motion.temperature").get<double>();
  sampling.max_seconds = cfg.at("motion.max_seconds").get<double>();
  sampling.output_fps = cfg.at("motion.output_fps").get<double>();
  c.motion = std::make_shared<product::Motion>(motion::MotionGenerator::load(cfg.at("motion.models_dir").get<std::string>()),
                                               sampling);
  out->fear_classes_ = c.motion->fear_classes();
  c.retarget = std::make_shared<product::Retarget>(model, kin.retarget, kin.control_period_s, 0.25);
  c.turn_planner = std::make_shared<product::HeadTurn>(model, kin.head_turn);
  c.scorer = std::make_shared<fusion::SourceScorer>(
      fusion::RelationTable::load(fc["relations"].get<std::string>()),
      fusion::ScorerParams{fc["min_score"].get<double>(), fc["min_confidence"].get<double>(), cfg.at("sound.unsure_threshold").get<double>(),
                           cfg.at("sound.top_class_min_probability").get<double>()});

  FearModuleParams fp;
  const auto& fcl = pc["fear_class"];
  fp.fear_class.mode = fear_class_mode_from_string(fcl["mode"].get<std::string>());
  fp.fear_class.fixed = fcl["fixed"].get<std::string>();
  fp.fear_class.per_sound = fcl["per_sound"].get<std::map<std::string, std::string>>();
  fp.fear_class.fallback = fcl["fallback"].get<std::string>();
  fp.sound_during_trial = pc["sound_during_trial"].get<std::string>();
  fp.trial_timeout_s = pc["trial_timeout_s"].get<double>();
  fp.clip_dir = pc["clip_dir"].get<std::string>();
  fp.turn_timeout_s = pc["turn_timeout_s"].get<double>();
  fp.arms_timeout_s = pc["arms_timeout_s"].get<double>();
  fp.clip_timeout_s = pc["clip_timeout_s"].get<double>();
  fp.scenario_onset_timeout_s = pc["scenario_onset_timeout_s"].get<double>();
  fp.merge_bearing_deg = cfg.at("detector.merge_tolerance_deg").get<double>();
  fp.wait_arms_before_done = pc["wait_arms_before_done"].get<bool>();
  fp.joint_event_hz = pc["joint_event_hz"].get<double>();
  fp.audio_level_hz = pc["audio_level_hz"].get<double>();
  fp.distance_scale_deg = fc["distance_scale_deg"].get<double>();
  fp.others_share = fc["others_share"].get<double>();
  out->fear_ = std::make_unique<FearModule>(out->robot_, std::move(c), fp, bus, emitter);
  out->fear_->start();
  return out;
}

}  // namespace startle::pipeline
