#include "models/motion/bvh.hpp"

#include <Eigen/Geometry>
#include <charconv>
#include <cmath>
#include <fstream>
#include <numbers>
#include <optional>
#include <set>
#include <sstream>
#include <string_view>

namespace startle::motion {
namespace {

namespace fs = std::filesystem;

struct Token {
  std::string_view text;
  std::size_t line = 0;  // 1-based
};

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

// The whitespace-separated words of one line.
std::vector<std::string_view> split_words(std::string_view line) {
  std::vector<std::string_view> words;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_space(line[i])) ++i;
    const std::size_t start = i;
    while (i < line.size() && !is_space(line[i])) ++i;
    if (i > start) words.push_back(line.substr(start, i - start));
  }
  return words;
}

// Hands out the hierarchy's words one by one while remembering their line, and gives the rest of
// the file line by line once the frame lines begin (a frame must be one line, so the values'
// count can be checked per line).
class Cursor {
 public:
  Cursor(std::string_view text, std::string origin) : origin_(std::move(origin)) {
    std::size_t start = 0;
    while (start <= text.size()) {
      const std::size_t end = text.find('\n', start);
      if (end == std::string_view::npos) {
        lines_.push_back(text.substr(start));
        break;
      }
      lines_.push_back(text.substr(start, end - start));
      start = end + 1;
    }
  }

  const std::string& origin() const { return origin_; }

  std::optional<Token> next() {
    while (line_ < lines_.size()) {
      if (words_line_ != line_) {
        words_ = split_words(lines_[line_]);
        words_line_ = line_;
        word_ = 0;
      }
      if (word_ < words_.size()) return Token{words_[word_++], line_ + 1};
      ++line_;
    }
    return std::nullopt;
  }

  // The next word, or an error saying what was expected at the end of the file.
  Token expect_any(const std::string& what) {
    auto t = next();
    if (!t) throw BvhError(origin_, lines_.size(), "unexpected end of file, expected " + what);
    return *t;
  }

  Token expect(std::string_view word) {
    const Token t = expect_any("'" + std::string(word) + "'");
    if (t.text != word)
      throw BvhError(origin_, t.line, "expected '" + std::string(word) + "', found '" + std::string(t.text) + "'");
    return t;
  }

  // True when the current line holds no more words (checked after "Frame Time: t").
  bool rest_of_line_empty() const { return words_line_ != line_ || word_ >= words_.size(); }
  // Lines after the current one, with their 1-based numbers starting at first_rest_line().
  std::size_t first_rest_line() const { return line_ + 2; }
  std::size_t line_count() const { return lines_.size(); }
  std::string_view line(std::size_t one_based) const { return lines_[one_based - 1]; }

 private:
  std::string origin_;
  std::vector<std::string_view> lines_;
  std::size_t line_ = 0;
  std::vector<std::string_view> words_;
  std::size_t words_line_ = static_cast<std::size_t>(-1);
  std::size_t word_ = 0;
};

double parse_number(std::string_view word, const std::string& origin, std::size_t line, const std::string& what) {
  std::string_view digits = word;
  if (!digits.empty() && digits.front() == '+') digits.remove_prefix(1);  // from_chars refuses a leading '+'
  double v = 0.0;
  const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), v);
  if (ec != std::errc() || end != digits.data() + digits.size() || digits.empty())
    throw BvhError(origin, line, what + ": '" + std::string(word) + "' is not a number");
  if (!std::isfinite(v)) throw BvhError(origin, line, what + ": '" + std::string(word) + "' is not a finite number");
  return v;
}

std::size_t parse_count(const Token& t, const std::string& origin, const std::string& what, std::size_t max) {
  std::size_t v = 0;
  const auto [end, ec] = std::from_chars(t.text.data(), t.text.data() + t.text.size(), v);
  if (ec != std::errc() || end != t.text.data() + t.text.size())
    throw BvhError(origin, t.line, what + ": '" + std::string(t.text) + "' is not a whole number");
  if (v > max) throw BvhError(origin, t.line, what + " " + std::to_string(v) + " is more than " + std::to_string(max));
  return v;
}

std::optional<BvhChannel> channel_from_name(std::string_view name) {
  if (name == "Xposition") return BvhChannel::x_position;
  if (name == "Yposition") return BvhChannel::y_position;
  if (name == "Zposition") return BvhChannel::z_position;
  if (name == "Xrotation") return BvhChannel::x_rotation;
  if (name == "Yrotation") return BvhChannel::y_rotation;
  if (name == "Zrotation") return BvhChannel::z_rotation;
  return std::nullopt;
}

// Reads "OFFSET x y z" and "CHANNELS n name…" of the joint just opened by '{'.
void parse_joint_header(Cursor& in, BvhJoint& joint, std::size_t& channel_count) {
  in.expect("OFFSET");
  for (int k = 0; k < 3; ++k) {
    const Token t = in.expect_any("an OFFSET value");
    joint.offset(k) = parse_number(t.text, in.origin(), t.line, "OFFSET of '" + joint.name + "'");
  }
  if (joint.end_site) return;
  in.expect("CHANNELS");
  const Token count_token = in.expect_any("the number of channels");
  const std::size_t count = parse_count(count_token, in.origin(), "CHANNELS of '" + joint.name + "'", 6);
  std::set<BvhChannel> seen;
  for (std::size_t c = 0; c < count; ++c) {
    const Token t = in.expect_any("a channel name");
    const auto channel = channel_from_name(t.text);
    if (!channel)
      throw BvhError(in.origin(), t.line,
                     "unknown channel '" + std::string(t.text) + "' of joint '" + joint.name +
                         "' (expected Xposition, Yposition, Zposition, Xrotation, Yrotation or Zrotation)");
    if (!seen.insert(*channel).second)
      throw BvhError(in.origin(), t.line, "channel '" + std::string(t.text) + "' listed twice for joint '" + joint.name + "'");
    joint.channels.push_back(*channel);
  }
  joint.first_channel = channel_count;
  channel_count += count;
}

// HIERARCHY ROOT name { … } with nested JOINT / End Site blocks, iteratively so that a deeply
// nested (or hostile) file cannot overflow the stack.
void parse_hierarchy(Cursor& in, BvhMotion& m, const BvhLimits& limits) {
  const auto first = in.next();
  if (!first) throw BvhError(in.origin(), 1, "empty file");
  if (first->text != "HIERARCHY")
    throw BvhError(in.origin(), first->line, "expected 'HIERARCHY', found '" + std::string(first->text) + "' (not a BVH file?)");
  const Token root = in.expect("ROOT");
  std::vector<int> open;  // joints whose '{' has not been closed yet
  std::set<std::string> names;
  auto open_joint = [&](const Token& keyword, std::string name, bool end_site) {
    if (m.joints.size() >= limits.max_joints)
      throw BvhError(in.origin(), keyword.line, "more than " + std::to_string(limits.max_joints) + " joints");
    if (!end_site && !names.insert(name).second)
      throw BvhError(in.origin(), keyword.line, "duplicate joint name '" + name + "'");
    BvhJoint j;
    j.name = std::move(name);
    j.parent = open.empty() ? -1 : open.back();
    j.end_site = end_site;
    j.line = keyword.line;
    const Token brace = in.expect_any("'{'");
    if (brace.text != "{")
      throw BvhError(in.origin(), brace.line, "missing '{' after " + std::string(keyword.text) + " '" + j.name +
                                                  "' (found '" + std::string(brace.text) + "')");
    parse_joint_header(in, j, m.channel_count);
    open.push_back(static_cast<int>(m.joints.size()));
    m.joints.push_back(std::move(j));
  };
  open_joint(root, std::string(in.expect_any("the root's name").text), false);
  while (!open.empty()) {
    auto t = in.next();
    const BvhJoint& current = m.joints[static_cast<std::size_t>(open.back())];
    if (!t)
      throw BvhError(in.origin(), in.line_count(),
                     "missing '}' for joint '" + current.name + "' opened on line " + std::to_string(current.line));
    if (t->text == "}") {
      open.pop_back();
    } else if (t->text == "JOINT" && !current.end_site) {
      const Token name = in.expect_any("a joint name");
      if (name.text == "{") throw BvhError(in.origin(), name.line, "JOINT without a name");
      open_joint(*t, std::string(name.text), false);
    } else if (t->text == "End" && !current.end_site) {
      in.expect("Site");
      open_joint(*t, current.name + "/End Site", true);
    } else if (t->text == "MOTION") {
      throw BvhError(in.origin(), t->line,
                     "MOTION before the hierarchy is closed: missing '}' for joint '" + current.name + "' opened on line " +
                         std::to_string(current.line));
    } else {
      throw BvhError(in.origin(), t->line, "unexpected '" + std::string(t->text) + "' in joint '" + current.name +
                                               "' (expected JOINT, End Site or '}')");
    }
  }
}

void parse_motion(Cursor& in, BvhMotion& m) {
  const Token motion = in.expect_any("MOTION");
  if (motion.text == "ROOT") throw BvhError(in.origin(), motion.line, "more than one ROOT (not supported)");
  if (motion.text == "}") throw BvhError(in.origin(), motion.line, "'}' without a matching '{'");
  if (motion.text != "MOTION")
    throw BvhError(in.origin(), motion.line, "expected 'MOTION', found '" + std::string(motion.text) + "'");
  in.expect("Frames:");
  const Token frames_token = in.expect_any("the number of frames");
  const std::size_t declared = parse_count(frames_token, in.origin(), "Frames:", std::size_t{1} << 40);
  in.expect("Frame");
  in.expect("Time:");
  const Token time_token = in.expect_any("the frame time");
  m.frame_time_s = parse_number(time_token.text, in.origin(), time_token.line, "Frame Time");
  if (m.frame_time_s <= 0 || m.frame_time_s > 10)
    throw BvhError(in.origin(), time_token.line, "Frame Time " + std::string(time_token.text) + " s is outside (0, 10]");
  if (!in.rest_of_line_empty())
    throw BvhError(in.origin(), time_token.line, "unexpected text after the frame time (frame values start on the next line)");

  const std::size_t first = in.first_rest_line();
  for (std::size_t line = first; line <= in.line_count(); ++line) {
    const auto words = split_words(in.line(line));
    if (words.empty()) continue;  // blank lines (typically a trailing newline) carry no frame
    const std::size_t frame = m.frame_lines.size();
    if (frame == declared)
      throw BvhError(in.origin(), line, "more frame lines than 'Frames: " + std::to_string(declared) + "' declares");
    if (words.size() != m.channel_count)
      throw BvhError(in.origin(), line, "frame " + std::to_string(frame) + " has " + std::to_string(words.size()) +
                                            " values, but the hierarchy has " + std::to_string(m.channel_count) + " channels");
    for (const auto& w : words) m.values.push_back(parse_number(w, in.origin(), line, "frame " + std::to_string(frame)));
    m.frame_lines.push_back(line);
  }
  if (m.frame_lines.size() != declared)
    throw BvhError(in.origin(), frames_token.line, "'Frames: " + std::to_string(declared) + "' but " +
                                                       std::to_string(m.frame_lines.size()) +
                                                       " frame lines follow (the file ends on line " +
                                                       std::to_string(in.line_count()) + ")");
  if (declared == 0) throw BvhError(in.origin(), frames_token.line, "no frames");
}

Eigen::Matrix3d axis_rotation(int axis, double degrees) {
  return Eigen::AngleAxisd(degrees * std::numbers::pi / 180.0, Eigen::Vector3d::Unit(axis)).toRotationMatrix();
}

}  // namespace

int BvhMotion::find_joint(const std::string& name) const {
  for (std::size_t i = 0; i < joints.size(); ++i)
    if (!joints[i].end_site && joints[i].name == name) return static_cast<int>(i);
  return -1;
}

BvhMotion parse_bvh(const std::string& text, const std::string& origin, const BvhLimits& limits) {
  if (text.size() > limits.max_bytes)
    throw BvhError(origin, 1, "file is " + std::to_string(text.size()) + " bytes, more than the limit of " +
                                  std::to_string(limits.max_bytes));
  if (text.find('\0') != std::string::npos) throw BvhError(origin, 1, "NUL byte (is this a binary file?)");
  std::string_view body(text);
  if (body.substr(0, 3) == "\xEF\xBB\xBF") body.remove_prefix(3);  // a UTF-8 BOM some Windows tools write
  Cursor in(body, origin);
  BvhMotion m;
  m.origin = origin;
  parse_hierarchy(in, m, limits);
  parse_motion(in, m);
  return m;
}

BvhMotion read_bvh(const fs::path& file, const BvhLimits& limits) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) throw MotionDataError(file.string(), "not a file");
  const auto size = fs::file_size(file, ec);
  if (ec) throw MotionDataError(file.string(), "cannot read: " + ec.message());
  // Checked before reading, so an oversized file never lands in memory.
  if (size > limits.max_bytes)
    throw BvhError(file.string(), 1, "file is " + std::to_string(size) + " bytes, more than the limit of " +
                                         std::to_string(limits.max_bytes));
  std::ifstream in(file, std::ios::binary);
  if (!in) throw MotionDataError(file.string(), "cannot open");
  std::ostringstream s;
  s << in.rdbuf();
  return parse_bvh(s.str(), file.string(), limits);
}

Eigen::Matrix3d bvh_local_rotation(const std::vector<BvhChannel>& channels, const double* values) {
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  for (std::size_t c = 0; c < channels.size(); ++c) {
    switch (channels[c]) {
      case BvhChannel::x_rotation: r = r * axis_rotation(0, values[c]); break;
      case BvhChannel::y_rotation: r = r * axis_rotation(1, values[c]); break;
      case BvhChannel::z_rotation: r = r * axis_rotation(2, values[c]); break;
      default: break;
    }
  }
  return r;
}

std::vector<Eigen::Vector3d> bvh_joint_positions(const BvhMotion& m, std::size_t frame, double unit_scale) {
  if (frame >= m.frame_count()) throw std::out_of_range("bvh_joint_positions: frame out of range");
  const double* row = m.values.data() + frame * m.channel_count;
  std::vector<Eigen::Vector3d> position(m.joints.size());
  std::vector<Eigen::Matrix3d> rotation(m.joints.size());
  for (std::size_t i = 0; i < m.joints.size(); ++i) {
    const BvhJoint& j = m.joints[i];
    const double* v = row + j.first_channel;
    Eigen::Vector3d local = j.offset;
    for (std::size_t c = 0; c < j.channels.size(); ++c) {
      switch (j.channels[c]) {
        case BvhChannel::x_position: local.x() += v[c]; break;
        case BvhChannel::y_position: local.y() += v[c]; break;
        case BvhChannel::z_position: local.z() += v[c]; break;
        default: break;
      }
    }
    const Eigen::Matrix3d r = bvh_local_rotation(j.channels, v);
    if (j.parent < 0) {
      position[i] = local;
      rotation[i] = r;
    } else {
      const auto p = static_cast<std::size_t>(j.parent);
      position[i] = position[p] + rotation[p] * local;
      rotation[i] = rotation[p] * r;
    }
  }
  for (auto& p : position) p *= unit_scale;
  return position;
}

}  // namespace startle::motion
