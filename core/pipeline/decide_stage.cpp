#include "core/pipeline/decide_stage.hpp"

#include "core/fusion/sentence.hpp"
#include "core/pipeline/trial_context.hpp"
#include "core/vision/angular_distance.hpp"
#include "core/vision/view_merge.hpp"

namespace startle::pipeline {

Decision decide(const fusion::SourceScorer& scorer, const std::vector<ViewRecord>& views,
                const std::vector<std::string>& class_names, const std::vector<float>& probabilities,
                double sound_azimuth_deg, const DecideParams& params) {
  const auto w = Clock::now();
  // Only detections that map to a scene object take part (Table 1 has nothing for the rest).
  std::vector<vision::LocatedDetection> sightings;
  for (const auto& view : views)
    for (std::size_t i = 0; i < view.detections.size() && i < view.bearings_deg.size(); ++i) {
      if (view.detections[i].object.empty()) continue;
      vision::LocatedDetection l;
      l.detection = view.detections[i];
      l.view = view.index;
      l.index = static_cast<int>(i);
      l.azimuth_deg = view.bearings_deg[i];
      sightings.push_back(std::move(l));
    }
  Decision d;
  for (const auto& s : vision::merge_views(sightings, params.merge_tolerance_deg)) {
    fusion::ObjectObservation o;
    o.object = s.detection.object;
    o.confidence = s.detection.confidence;
    o.bearing_deg = s.azimuth_deg;
    o.distance = vision::normalised_angular_distance(s.azimuth_deg, sound_azimuth_deg, params.distance_scale_deg);
    o.view = s.view;
    o.detection = s.index;
    d.observations.push_back(o);
  }
  std::vector<fusion::SoundHypothesis> sounds;
  for (std::size_t i = 0; i < class_names.size() && i < probabilities.size(); ++i)
    sounds.push_back({class_names[i], probabilities[i]});
  d.scores = scorer.score(sounds, d.observations);
  d.sentence = fusion::verdict_sentence(d.scores.verdict);
  d.scoring_ms = ms_since(w);
  return d;
}

}  // namespace startle::pipeline
