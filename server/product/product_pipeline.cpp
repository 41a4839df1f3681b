#include "server/product/product_pipeline.hpp"

#include "server/product/product_adapters.hpp"
#include "server/robot_link/ws_bridge_link.hpp"

namespace startle::pipeline {

void FearPipeline::set_scene(const Scenario& s) {
    if (!sim_) throw std::logic_error("scenarios need the simulated robot (robot.kind = sim)");
    robot::SceneCameraSpec scene = scene_base_;
    scene.objects = s.objects;
    sim_->set_scene(std::move(scene));
    sim_->set_noise_dbfs(s.noise_dbfs);
    sim_->reset_pose();
  }

std::string FearPipeline::start_scenario(const Scenario& s, std::uint64_t seed) {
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

std::string FearPipeline::trigger(const audio::AudioClip& clip, double azimuth_deg, double elevation_deg,
                                  const Scenario* scene, std::uint64_t seed, double max_seconds) {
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

std::string FearPipeline::start_scenario(const std::string& name, std::uint64_t seed) {
    return start_scenario(find_scenario(scenario_dir_, name), seed);
  }

std::unique_ptr<FearPipeline> build_fear_module(const config::Config& cfg, EventBus& bus) {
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
    out->naoqi_ = std::make_shared<robot::NaoqiRobot>(np, std::make_unique<server::WsBridgeLink>(np.bind, np.port));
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
      // The sound starts in a quiet room: after any earlier one has played out (a 4.5 s siren
      // outlasts its trial), or its onset would not be sudden and the trial would not start.
      const double quiet_in_s = sim->sounds_end_s() + 0.5 - sim->now_s();
      return sim->emit_sound(e.mono, e.sample_rate, p, std::max(0.2, quiet_in_s));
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
  // The refined direction is sent once audio.doa.window_s of the sound is in; allow a few blocks.
  fp.reaim_min_deg = cfg.at("kinematics.head_turn.reaim_min_deg").get<double>();
  fp.reaim_wait_s = fp.reaim_min_deg < 180 ? cfg.at("audio.doa.window_s").get<double>() + 0.1 : 0.0;
  fp.arms_timeout_s = pc["arms_timeout_s"].get<double>();
  fp.clip_timeout_s = pc["clip_timeout_s"].get<double>();
  fp.early = early_decision_rule(cfg);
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

EarlyDecisionRule early_decision_rule(const config::Config& cfg) {
  EarlyDecisionRule r;
  r.min_probability = cfg.at("sound.early_min_probability").get<double>();
  r.agree_min_probability = cfg.at("sound.early_agree_min_probability").get<double>();
  check_early_decision_rule(r);
  return r;
}

}  // namespace startle::pipeline
