// Decide: one observation per physical object (the same object seen in two overlapping views
// at nearly the same bearing is one, core/vision/view_merge), its Eq. 2 distance from the sound,
// then every (sound, object) pair scored and the verdict chosen (core/fusion).
#pragma once
#include <string>
#include <vector>

#include "core/fusion/source_scorer.hpp"
#include "core/pipeline/trial_record.hpp"

namespace startle::pipeline {

struct DecideParams {
  double distance_scale_deg = 45.45;  // Eq. 2 distance 1 at this offset from the sound
  double merge_tolerance_deg = 8;     // same object within this in two views = one object
};

struct Decision {
  std::vector<fusion::ObjectObservation> observations;  // merged, most confident first
  fusion::ScoreResult scores;
  std::string sentence;
  double scoring_ms = -1;
};

// `views` with their detections and bearings; probabilities over class_names.
Decision decide(const fusion::SourceScorer& scorer, const std::vector<ViewRecord>& views,
                const std::vector<std::string>& class_names, const std::vector<float>& probabilities,
                double sound_azimuth_deg, const DecideParams& params);

}  // namespace startle::pipeline
