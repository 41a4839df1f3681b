#include "core/kinematics/nao_model.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <set>
#include <sstream>

namespace startle::kinematics {
namespace {

using nlohmann::json;
constexpr double kHalfPi = std::numbers::pi / 2;
constexpr double kMmToM = 1e-3;

[[noreturn]] void fail(const std::string& origin, const std::string& what) {
  throw NaoModelError(origin + ": " + what);
}

void require_finite_positive(double v, const std::string& origin, const std::string& what) {
  if (!std::isfinite(v) || v <= 0) fail(origin, what + " must be a positive number");
}

ArmChain build_chain(const NaoLengths& l, ArmSide side) {
  const double s = NaoModel::side_sign(side);
  ArmChain c;
  c.base = Eigen::Vector3d(0, s * l.shoulder_offset_y, l.shoulder_offset_z);
  // Kofinas' table (nao.md §1.3); row 5 carries no length, the forearm is in the end transform.
  c.dh[kShoulderPitch] = {0, -kHalfPi, 0, 0, 1, 0};
  c.dh[kShoulderRoll] = {0, kHalfPi, 0, kHalfPi, 1, 0};
  c.dh[kElbowYaw] = {s * l.elbow_offset_y, kHalfPi, l.upper_arm_length, 0, 1, 0};
  c.dh[kElbowRoll] = {0, -kHalfPi, 0, 0, 1, 0};
  c.dh[kWristYaw] = {0, kHalfPi, 0, 0, 1, 0};
  for (DhRow& row : c.dh) row.cos_alpha = std::cos(row.alpha), row.sin_alpha = std::sin(row.alpha);
  c.end_rotation = (Eigen::AngleAxisd(-kHalfPi, Eigen::Vector3d::UnitX()) *
                    Eigen::AngleAxisd(-kHalfPi, Eigen::Vector3d::UnitZ()))
                       .toRotationMatrix();
  c.wrist_x = l.lower_arm_length;
  c.hand_point = Eigen::Vector3d(l.lower_arm_length + l.hand_offset_x, 0, -l.hand_offset_z);
  return c;
}

const json& member(const json& obj, const std::string& key, const std::string& origin, const std::string& path) {
  if (!obj.is_object()) fail(origin, path + ": expected an object");
  auto it = obj.find(key);
  if (it == obj.end()) fail(origin, (path.empty() ? key : path + "." + key) + ": is required");
  return *it;
}

double number(const json& obj, const std::string& key, const std::string& origin, const std::string& path) {
  const json& v = member(obj, key, origin, path);
  const std::string p = path.empty() ? key : path + "." + key;
  if (!v.is_number()) fail(origin, p + ": expected a number");
  const double d = v.get<double>();
  if (!std::isfinite(d)) fail(origin, p + ": not finite");
  return d;
}

Eigen::Vector3d vec3_mm(const json& obj, const std::string& key, const std::string& origin, const std::string& path) {
  const json& v = member(obj, key, origin, path);
  const std::string p = path + "." + key;
  if (!v.is_array() || v.size() != 3) fail(origin, p + ": expected an array of 3 numbers");
  Eigen::Vector3d out;
  for (int i = 0; i < 3; ++i) {
    if (!v[i].is_number()) fail(origin, p + ": expected an array of 3 numbers");
    out[i] = v[i].get<double>() * kMmToM;
  }
  return out;
}

void reject_unknown(const json& obj, const std::set<std::string>& known, const std::string& origin,
                    const std::string& path) {
  for (const auto& [k, unused] : obj.items())
    if (!known.count(k)) fail(origin, (path.empty() ? k : path + "." + k) + ": unknown key");
}

}  // namespace

const std::array<std::string, kArmJointCount>& NaoModel::arm_joint_names(ArmSide side) {
  static const std::array<std::string, kArmJointCount> left{"LShoulderPitch", "LShoulderRoll", "LElbowYaw",
                                                           "LElbowRoll", "LWristYaw"};
  static const std::array<std::string, kArmJointCount> right{"RShoulderPitch", "RShoulderRoll", "RElbowYaw",
                                                            "RElbowRoll", "RWristYaw"};
  return side == ArmSide::left ? left : right;
}

const std::vector<std::string>& NaoModel::joint_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n{"HeadYaw", "HeadPitch"};
    for (ArmSide s : kArmSides)
      for (const auto& j : arm_joint_names(s)) n.push_back(j);
    return n;
  }();
  return names;
}

NaoModel::NaoModel(NaoModelSpec spec, const std::string& origin) : spec_(std::move(spec)) {
  const NaoLengths& l = spec_.lengths;
  const std::pair<const char*, double> lengths[] = {
      {"neck_offset_z", l.neck_offset_z},     {"shoulder_offset_y", l.shoulder_offset_y},
      {"shoulder_offset_z", l.shoulder_offset_z}, {"upper_arm_length", l.upper_arm_length},
      {"lower_arm_length", l.lower_arm_length}, {"hand_offset_x", l.hand_offset_x}};
  for (const auto& [n, v] : lengths) require_finite_positive(v, origin, std::string("lengths.") + n);
  if (!std::isfinite(l.elbow_offset_y) || l.elbow_offset_y < 0) fail(origin, "lengths.elbow_offset_y must be >= 0");
  if (!std::isfinite(l.hand_offset_z) || l.hand_offset_z < 0) fail(origin, "lengths.hand_offset_z must be >= 0");

  std::set<std::string> seen;
  for (const auto& j : spec_.joints) {
    if (std::find(joint_names().begin(), joint_names().end(), j.name) == joint_names().end())
      fail(origin, "joints." + j.name + ": unknown joint");
    if (!seen.insert(j.name).second) fail(origin, "joints." + j.name + ": given twice");
    if (!std::isfinite(j.min_rad) || !std::isfinite(j.max_rad) || !(j.min_rad < j.max_rad))
      fail(origin, "joints." + j.name + ": needs finite min_rad < max_rad");
    require_finite_positive(j.max_velocity_rad_s, origin, "joints." + j.name + ".max_velocity_rad_s");
  }
  for (const auto& n : joint_names())
    if (!seen.count(n)) fail(origin, "joints." + n + ": is required");
  for (ArmSide s : kArmSides)
    for (int i = 0; i < kArmJointCount; ++i) arm_joints_[static_cast<int>(s)][i] = joint(arm_joint_names(s)[i]);
  head_yaw_ = joint("HeadYaw");
  head_pitch_ = joint("HeadPitch");

  const auto& table = spec_.head_pitch_table;
  if (table.size() < 2) fail(origin, "head_pitch_limits_rad: needs at least 2 rows");
  for (std::size_t i = 0; i < table.size(); ++i) {
    const auto& r = table[i];
    if (!std::isfinite(r.yaw_rad) || !std::isfinite(r.pitch_min_rad) || !std::isfinite(r.pitch_max_rad) ||
        !(r.pitch_min_rad < r.pitch_max_rad))
      fail(origin, "head_pitch_limits_rad[" + std::to_string(i) + "]: needs finite yaw and pitch min < max");
    if (i > 0 && !(table[i - 1].yaw_rad < r.yaw_rad))
      fail(origin, "head_pitch_limits_rad: rows must be sorted by strictly increasing yaw");
  }

  require_finite_positive(spec_.arm_radii.upper_arm, origin, "collision.upper_arm_radius_mm");
  require_finite_positive(spec_.arm_radii.forearm, origin, "collision.forearm_radius_mm");
  require_finite_positive(spec_.arm_radii.hand, origin, "collision.hand_radius_mm");
  for (const auto& c : spec_.body) {
    if (c.part != "head" && c.part != "torso") fail(origin, "collision.body." + c.name + ": part must be head or torso");
    require_finite_positive(c.radius, origin, "collision.body." + c.name + ".radius_mm");
    if (!c.a.allFinite() || !c.b.allFinite()) fail(origin, "collision.body." + c.name + ": non-finite point");
  }
  for (ArmSide s : kArmSides) chains_[static_cast<int>(s)] = build_chain(l, s);
}

const JointInfo& NaoModel::joint(const std::string& name) const {
  for (const auto& j : spec_.joints)
    if (j.name == name) return j;
  throw NaoModelError("NaoModel: unknown joint '" + name + "'");
}

std::pair<double, double> NaoModel::head_pitch_range(double yaw) const {
  const auto& t = spec_.head_pitch_table;
  double lo, hi;
  if (yaw <= t.front().yaw_rad) {
    lo = t.front().pitch_min_rad, hi = t.front().pitch_max_rad;
  } else if (yaw >= t.back().yaw_rad) {
    lo = t.back().pitch_min_rad, hi = t.back().pitch_max_rad;
  } else {
    std::size_t i = 1;
    while (t[i].yaw_rad < yaw) ++i;
    const double w = (yaw - t[i - 1].yaw_rad) / (t[i].yaw_rad - t[i - 1].yaw_rad);
    lo = t[i - 1].pitch_min_rad + w * (t[i].pitch_min_rad - t[i - 1].pitch_min_rad);
    hi = t[i - 1].pitch_max_rad + w * (t[i].pitch_max_rad - t[i - 1].pitch_max_rad);
  }
  return {std::max(lo, head_pitch_.min_rad), std::min(hi, head_pitch_.max_rad)};
}

NaoModel nao_model_default() { return NaoModel(nao_model_default_spec(), "built-in NAO V5 model"); }

NaoModel nao_model_from_json(const json& doc, const std::string& origin) {
  if (!doc.is_object()) fail(origin, "model file must hold a JSON object");
  reject_unknown(doc, {"name", "description", "lengths_mm", "joints", "head_pitch_limits_rad", "collision"}, origin, "");
  NaoModelSpec spec;
  const json& name = member(doc, "name", origin, "");
  if (!name.is_string()) fail(origin, "name: expected a string");
  spec.name = name.get<std::string>();

  const json& lj = member(doc, "lengths_mm", origin, "");
  reject_unknown(lj, {"neck_offset_z", "shoulder_offset_y", "shoulder_offset_z", "upper_arm_length", "elbow_offset_y",
                      "lower_arm_length", "hand_offset_x", "hand_offset_z"},
                 origin, "lengths_mm");
  auto len = [&](const char* k) { return number(lj, k, origin, "lengths_mm") * kMmToM; };
  spec.lengths = {len("neck_offset_z"),    len("shoulder_offset_y"), len("shoulder_offset_z"), len("upper_arm_length"),
                  len("elbow_offset_y"),   len("lower_arm_length"),  len("hand_offset_x"),     len("hand_offset_z")};

  const json& jj = member(doc, "joints", origin, "");
  if (!jj.is_object()) fail(origin, "joints: expected an object");
  for (const auto& [jname, j] : jj.items()) {
    const std::string p = "joints." + jname;
    reject_unknown(j, {"min_rad", "max_rad", "max_velocity_rad_s"}, origin, p);
    spec.joints.push_back({jname, number(j, "min_rad", origin, p), number(j, "max_rad", origin, p),
                           number(j, "max_velocity_rad_s", origin, p)});
  }

  const json& tj = member(doc, "head_pitch_limits_rad", origin, "");
  if (!tj.is_array() || tj.size() > 1000) fail(origin, "head_pitch_limits_rad: expected an array of [yaw, min, max] rows");
  for (std::size_t i = 0; i < tj.size(); ++i) {
    const json& r = tj[i];
    if (!r.is_array() || r.size() != 3 || !r[0].is_number() || !r[1].is_number() || !r[2].is_number())
      fail(origin, "head_pitch_limits_rad[" + std::to_string(i) + "]: expected [yaw, min, max]");
    spec.head_pitch_table.push_back({r[0].get<double>(), r[1].get<double>(), r[2].get<double>()});
  }

  const json& cj = member(doc, "collision", origin, "");
  reject_unknown(cj, {"description", "upper_arm_radius_mm", "forearm_radius_mm", "hand_radius_mm", "body"}, origin,
                 "collision");
  spec.arm_radii = {number(cj, "upper_arm_radius_mm", origin, "collision") * kMmToM,
                    number(cj, "forearm_radius_mm", origin, "collision") * kMmToM,
                    number(cj, "hand_radius_mm", origin, "collision") * kMmToM};
  const json& bj = member(cj, "body", origin, "collision");
  if (!bj.is_array() || bj.size() > 1000) fail(origin, "collision.body: expected an array of capsules");
  for (std::size_t i = 0; i < bj.size(); ++i) {
    const std::string p = "collision.body[" + std::to_string(i) + "]";
    const json& c = bj[i];
    reject_unknown(c, {"name", "part", "a_mm", "b_mm", "radius_mm"}, origin, p);
    const json& cn = member(c, "name", origin, p);
    const json& cp = member(c, "part", origin, p);
    if (!cn.is_string() || !cp.is_string()) fail(origin, p + ": name and part must be strings");
    spec.body.push_back({cn.get<std::string>(), cp.get<std::string>(), vec3_mm(c, "a_mm", origin, p),
                         vec3_mm(c, "b_mm", origin, p), number(c, "radius_mm", origin, p) * kMmToM});
  }
  return NaoModel(std::move(spec), origin);
}

NaoModel load_nao_model(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw NaoModelError(file.string() + ": cannot open model file");
  std::ostringstream text;
  text << in.rdbuf();
  json doc;
  try {
    doc = json::parse(text.str());
  } catch (const json::parse_error& e) {
    throw NaoModelError(file.string() + ": invalid JSON: " + e.what());
  }
  return nao_model_from_json(doc, file.string());
}

json nao_model_to_json(const NaoModelSpec& spec) {
  const auto mm = [](double m) { return m / kMmToM; };
  const auto v3 = [&](const Eigen::Vector3d& v) { return json::array({mm(v.x()), mm(v.y()), mm(v.z())}); };
  json doc;
  doc["name"] = spec.name;
  const NaoLengths& l = spec.lengths;
  doc["lengths_mm"] = {{"neck_offset_z", mm(l.neck_offset_z)},       {"shoulder_offset_y", mm(l.shoulder_offset_y)},
                       {"shoulder_offset_z", mm(l.shoulder_offset_z)}, {"upper_arm_length", mm(l.upper_arm_length)},
                       {"elbow_offset_y", mm(l.elbow_offset_y)},       {"lower_arm_length", mm(l.lower_arm_length)},
                       {"hand_offset_x", mm(l.hand_offset_x)},         {"hand_offset_z", mm(l.hand_offset_z)}};
  for (const auto& j : spec.joints)
    doc["joints"][j.name] = {{"min_rad", j.min_rad}, {"max_rad", j.max_rad}, {"max_velocity_rad_s", j.max_velocity_rad_s}};
  doc["head_pitch_limits_rad"] = json::array();
  for (const auto& r : spec.head_pitch_table)
    doc["head_pitch_limits_rad"].push_back({r.yaw_rad, r.pitch_min_rad, r.pitch_max_rad});
  doc["collision"] = {{"upper_arm_radius_mm", mm(spec.arm_radii.upper_arm)},
                      {"forearm_radius_mm", mm(spec.arm_radii.forearm)},
                      {"hand_radius_mm", mm(spec.arm_radii.hand)},
                      {"body", json::array()}};
  for (const auto& c : spec.body)
    doc["collision"]["body"].push_back(
        {{"name", c.name}, {"part", c.part}, {"a_mm", v3(c.a)}, {"b_mm", v3(c.b)}, {"radius_mm", mm(c.radius)}});
  return doc;
}

}  // namespace startle::kinematics
