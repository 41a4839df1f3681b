#include "models/motion/realism_eval.hpp"

#include <algorithm>
#include <set>
#include <stdexcept>

namespace startle::motion {
namespace {

using Index = Eigen::Index;

Eigen::MatrixXd select_rows(const Eigen::MatrixXd& m, const std::vector<Index>& rows) {
  Eigen::MatrixXd out(static_cast<Index>(rows.size()), m.cols());
  for (std::size_t i = 0; i < rows.size(); ++i) out.row(static_cast<Index>(i)) = m.row(rows[i]);
  return out;
}

// Rows whose class is `fear_class`, or every row when `fear_class` is empty.
std::vector<Index> rows_of(const FeatureTable& t, const std::string& fear_class) {
  std::vector<Index> rows;
  for (std::size_t i = 0; i < t.fear_classes.size(); ++i)
    if (fear_class.empty() || t.fear_classes[i] == fear_class) rows.push_back(static_cast<Index>(i));
  return rows;
}

// The subjects of `rows`, or none (each row its own group) when they name fewer than two.
std::vector<std::string> subject_groups(const FeatureTable& t, const std::vector<Index>& rows) {
  std::vector<std::string> groups;
  for (Index r : rows) groups.push_back(t.subjects[static_cast<std::size_t>(r)]);
  if (std::set<std::string>(groups.begin(), groups.end()).size() < 2) groups.clear();
  return groups;
}

std::vector<double> column_means(const Eigen::MatrixXd& m) {
  std::vector<double> v(static_cast<std::size_t>(m.cols()));
  for (Index j = 0; j < m.cols(); ++j) v[static_cast<std::size_t>(j)] = m.col(j).mean();
  return v;
}

void require_rows(const FeatureTable& t, const char* what, const KinematicFeatureOptions& f) {
  if (t.rows.rows() < 2)
    throw std::invalid_argument(std::string("eval motion --real: fewer than 2 ") + what + " clips last " +
                                std::to_string(f.window_s) + " s after their motion onset (" + std::to_string(t.skipped) +
                                " too short)");
}

}  // namespace

RealismReport evaluate_realism(const MotionGenerator& generator, const std::vector<std::string>& classes,
                               const std::vector<MotionClip>& real, const std::vector<MotionClip>& synthetic,
                               const RealismOptions& o) {
  if (o.samples_per_class < 1) throw std::invalid_argument("eval motion --real: samples per class must be >= 1");
  std::vector<MotionClip> generated;
  for (const auto& name : classes)
    for (int i = 0; i < o.samples_per_class; ++i) {
      const MotionSample s = generator.sample(name, o.seed + static_cast<std::uint64_t>(i), o.sample);
      MotionClip c;
      c.id = name + "_" + std::to_string(i);
      c.fps = s.fps;
      c.frames = s.frames;
      c.fear_class = name;
      generated.push_back(std::move(c));
    }
  const FeatureTable gen = kinematic_feature_table(generated, o.features);
  const FeatureTable real_t = kinematic_feature_table(real, o.features);
  const FeatureTable synth = kinematic_feature_table(synthetic, o.features);
  require_rows(gen, "generated", o.features);
  require_rows(real_t, "real", o.features);
  require_rows(synth, "synthetic", o.features);

  C2stOptions co = o.c2st;
  co.seed = o.seed;
  RealismReport r;
  r.n_real = static_cast<std::size_t>(real_t.rows.rows());
  r.n_generated = static_cast<std::size_t>(gen.rows.rows());
  r.n_synthetic = static_cast<std::size_t>(synth.rows.rows());
  r.n_real_skipped = real_t.skipped;
  r.n_generated_skipped = gen.skipped;
  r.n_synthetic_skipped = synth.skipped;
  const std::vector<std::string> real_groups = subject_groups(real_t, rows_of(real_t, ""));
  r.grouped_by_subject = !real_groups.empty();
  r.c2st_accuracy = c2st(gen.rows, {}, real_t.rows, real_groups, co).accuracy;
  r.c2st_accuracy_synthetic_baseline = c2st(synth.rows, {}, real_t.rows, real_groups, co).accuracy;
  r.mean_real = column_means(real_t.rows);
  r.mean_generated = column_means(gen.rows);
  r.mean_synthetic = column_means(synth.rows);

  // The real labels need not be generator classes (MPI EBMDB's are Fear/Surprise/Neutral): such a
  // label is compared with every generated motion, a label that names a class with that class's.
  for (const std::string& label : std::set<std::string>(real_t.fear_classes.begin(), real_t.fear_classes.end())) {
    LabelRealism& l = r.per_class[label];
    const bool is_class = std::find(classes.begin(), classes.end(), label) != classes.end();
    l.compared_with = is_class ? label : "all";
    const std::vector<Index> rows = rows_of(real_t, label);
    l.n_real = rows.size();
    const std::vector<Index> gen_rows = rows_of(gen, is_class ? label : "");
    const std::vector<Index> synth_rows = rows_of(synth, is_class ? label : "");
    if (rows.size() < static_cast<std::size_t>(co.folds) || gen_rows.size() < 2 || synth_rows.size() < 2) continue;
    const std::vector<std::string> groups = subject_groups(real_t, rows);
    const Eigen::MatrixXd real_rows = select_rows(real_t.rows, rows);
    l.scored = true;
    l.grouped_by_subject = !groups.empty();
    l.c2st_accuracy = c2st(select_rows(gen.rows, gen_rows), {}, real_rows, groups, co).accuracy;
    l.c2st_accuracy_synthetic_baseline = c2st(select_rows(synth.rows, synth_rows), {}, real_rows, groups, co).accuracy;
  }
  return r;
}

}  // namespace startle::motion
