// Classification scores: accuracy, top-2 accuracy, per-class precision / recall, the confusion
// matrix and accuracy per data source, from (true label, probabilities) pairs.
#pragma once
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace startle::sound::eval {

struct Prediction {
  int label;                  // index into the class list
  std::vector<float> probs;   // over the class list
  std::string source;
  std::string file;
};

struct ClassScore {
  double precision = 0, recall = 0;
  int n = 0;          // clips of this class
  int predicted = 0;  // clips predicted as this class
};

struct Metrics {
  std::vector<std::string> classes;
  int n = 0;
  double accuracy = 0, top2_accuracy = 0, balanced_accuracy = 0;
  std::vector<ClassScore> per_class;
  std::vector<std::vector<int>> confusion;  // [true][predicted]
  std::vector<std::pair<std::string, std::pair<int, int>>> per_source;  // source -> (correct, n)
};

Metrics compute_metrics(const std::vector<std::string>& classes, const std::vector<Prediction>& predictions);

// {"accuracy", "top2_accuracy", "balanced_accuracy", "n", "per_class": {name: {precision, recall, n}},
//  "confusion": {"labels": [...], "matrix": [[...]]}, "per_source": {source: {accuracy, n}}}
nlohmann::json metrics_to_json(const Metrics& m);

}  // namespace startle::sound::eval
