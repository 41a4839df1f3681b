#include "core/video/frame_renderer.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/video/arm_view.hpp"
#include "core/video/video_error.hpp"

namespace startle::video {

namespace {

const cv::Scalar kWhite(240, 240, 240), kGrey(150, 150, 150), kGreen(80, 220, 80), kYellow(40, 220, 255),
    kPanel(25, 25, 25);

void text(cv::Mat& img, const std::string& s, cv::Point at, double scale, cv::Scalar colour, int thickness = 1) {
  cv::putText(img, s, at + cv::Point(1, 1), cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(0, 0, 0), thickness + 1, cv::LINE_AA);
  cv::putText(img, s, at, cv::FONT_HERSHEY_SIMPLEX, scale, colour, thickness, cv::LINE_AA);
}

// Greedy word wrap to `max_px` at the given font scale.
std::vector<std::string> wrap(const std::string& s, double scale, int max_px) {
  std::vector<std::string> lines;
  std::string line, word;
  auto width_of = [&](const std::string& x) {
    int base = 0;
    return cv::getTextSize(x, cv::FONT_HERSHEY_SIMPLEX, scale, 1, &base).width;
  };
  auto flush_word = [&] {
    if (word.empty()) return;
    const std::string candidate = line.empty() ? word : line + " " + word;
    if (!line.empty() && width_of(candidate) > max_px) {
      lines.push_back(line);
      line = word;
    } else {
      line = candidate;
    }
    word.clear();
  };
  for (char c : s) {
    if (c == ' ') flush_word();
    else word += c;
  }
  flush_word();
  if (!line.empty()) lines.push_back(line);
  return lines;
}

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

}  // namespace

FrameRenderer::FrameRenderer(const TrialTimeline& timeline, kinematics::NaoModel model, int width, int height)
    : tl_(timeline), model_(std::move(model)), width_(width), height_(height) {
  if (width < 160 || height < 120 || width > 3840 || height > 2160 || width % 2 || height % 2)
    throw VideoError("video size " + std::to_string(width) + "x" + std::to_string(height) +
                     " not supported (even, 160x120 to 3840x2160)");
  for (const auto& v : tl_.views) {
    cv::Mat img = cv::imread(v.image.string(), cv::IMREAD_COLOR);
    if (img.empty()) throw VideoError("trial " + tl_.id + ": cannot read the view image " + v.image.string());
    images_.push_back(img);
  }
}

void FrameRenderer::draw_camera(cv::Mat& area, double t) const {
  area.setTo(kPanel);
  // The views taken by t, each placed where it lies relative to the current head direction
  // (the latest on top), so the head's turn pans across what the robot has seen. Before the
  // first capture: the first view, dimmed, sliding in as the head turns towards it.
  std::vector<std::size_t> shown;
  for (std::size_t i = 0; i < tl_.views.size(); ++i)
    if (tl_.views[i].captured_t <= t) shown.push_back(i);
  std::stable_sort(shown.begin(), shown.end(),
                   [&](std::size_t a, std::size_t b) { return tl_.views[a].captured_t < tl_.views[b].captured_t; });
  const bool live = !shown.empty();
  if (!live) shown.push_back(0);
  const double yaw = tl_.yaw_deg_at(t);
  int x0 = 0, y0 = 0;
  double fit = 1;
  for (std::size_t i : shown) {
    const auto& view = tl_.views[i];
    const cv::Mat& img = images_[i];
    fit = std::min(static_cast<double>(area.cols) / img.cols, static_cast<double>(area.rows) / img.rows);
    const cv::Size size(static_cast<int>(img.cols * fit), static_cast<int>(img.rows * fit));
    cv::Mat scaled;
    cv::resize(img, scaled, size, 0, 0, cv::INTER_AREA);
    if (!live) scaled *= 0.55;
    // Turning the head left (+yaw) moves the scene to the right in the image.
    const double px_per_deg = size.width / std::max(1.0, view.hfov_deg);
    x0 = (area.cols - size.width) / 2 + static_cast<int>(std::lround(std::remainder(yaw - view.yaw_deg, 360.0) * px_per_deg));
    y0 = (area.rows - size.height) / 2;
    const cv::Rect dst = cv::Rect(x0, y0, size.width, size.height) & cv::Rect(0, 0, area.cols, area.rows);
    if (dst.area() > 0) scaled(cv::Rect(dst.x - x0, dst.y - y0, dst.width, dst.height)).copyTo(area(dst));
  }
  const auto& view = tl_.views[shown.back()];
  if (live && view.detected_t >= 0 && view.detected_t <= t) {
    for (const auto& b : view.boxes) {
      const bool chosen = !tl_.verdict_object.empty() && b.object == tl_.verdict_object && tl_.verdict_t <= t;
      const cv::Scalar colour = chosen ? kYellow : (b.object.empty() ? kGrey : kGreen);
      const cv::Rect r(static_cast<int>(x0 + b.box.x * fit), static_cast<int>(y0 + b.box.y * fit),
                       static_cast<int>(b.box.width * fit), static_cast<int>(b.box.height * fit));
      cv::rectangle(area, r, colour, chosen ? 3 : 2, cv::LINE_AA);
      text(area, (b.object.empty() ? b.label : b.object) + fmt(" %.2f", b.confidence), r.tl() + cv::Point(3, 16), 0.5, colour);
    }
  }
  text(area, "robot camera  view " + std::to_string(view.index) + (live ? "" : " (turning)") + fmt("  yaw %+.0f deg", yaw),
       cv::Point(8, 20), 0.5, kWhite);
}

void FrameRenderer::draw_captions(cv::Mat& area, double t) const {
  area.setTo(kPanel);
  const double scale = area.rows >= 120 ? 0.55 : 0.45;
  const int line_h = static_cast<int>(26 * scale / 0.55);
  int y = line_h;
  std::string stage = "heard a loud sound";
  if (!tl_.views.empty() && t >= tl_.views.front().captured_t) stage = "looking";
  if (tl_.verdict_t >= 0 && t >= tl_.verdict_t) stage = "verdict";
  if (tl_.speech_start_t >= 0 && t >= tl_.speech_start_t) stage = "speaking";
  if (tl_.speech_start_t >= 0 && t >= tl_.speech_start_t + tl_.speech_duration_s) stage = "done";
  text(area, fmt("t = %5.2f s", t) + "   " + stage + fmt("   sound from %+.0f deg", tl_.azimuth_deg), cv::Point(8, y), scale, kWhite);
  y += line_h;
  if (tl_.classes_t >= 0 && t >= tl_.classes_t && !tl_.classes.empty())
    text(area, "heard: " + tl_.classes.front().first + fmt(" (p = %.2f)", tl_.classes.front().second) +
                   (tl_.fear_class.empty() ? "" : "   reaction: " + tl_.fear_class),
         cv::Point(8, y), scale, kWhite);
  y += line_h;
  if (tl_.verdict_t >= 0 && t >= tl_.verdict_t) text(area, "verdict: " + tl_.verdict, cv::Point(8, y), scale, kYellow);
  y += line_h;
  if (tl_.speech_start_t >= 0 && t >= tl_.speech_start_t) {
    const bool speaking = t < tl_.speech_start_t + tl_.speech_duration_s;
    for (const auto& l : wrap("\"" + (tl_.speech_text.empty() ? tl_.sentence : tl_.speech_text) + "\"", scale * 1.1, area.cols - 16)) {
      if (y > area.rows - 4) break;
      text(area, l, cv::Point(8, y), scale * 1.1, speaking ? kYellow : kGrey, speaking ? 2 : 1);
      y += line_h;
    }
  }
}

cv::Mat FrameRenderer::render(double t) const {
  cv::Mat frame(height_, width_, CV_8UC3, kPanel);
  const int caption_h = std::max(90, height_ * 3 / 10);
  const int arm_w = std::max(100, width_ * 3 / 10);
  cv::Mat camera = frame(cv::Rect(0, 0, width_ - arm_w, height_ - caption_h));
  cv::Mat arms = frame(cv::Rect(width_ - arm_w, 0, arm_w, height_ - caption_h));
  cv::Mat captions = frame(cv::Rect(0, height_ - caption_h, width_, caption_h));
  draw_camera(camera, t);
  draw_arm_view(arms, model_, tl_.angles_at(t));
  draw_captions(captions, t);
  cv::line(frame, cv::Point(width_ - arm_w, 0), cv::Point(width_ - arm_w, height_ - caption_h), cv::Scalar(90, 90, 90), 1);
  return frame;
}

cv::Mat render_title_card(int width, int height, const std::string& title, const std::vector<std::string>& subtitle) {
  cv::Mat img(height, width, CV_8UC3, cv::Scalar(20, 20, 20));
  const double scale = width / 640.0;
  int y = height / 2 - static_cast<int>(20 * scale);
  for (const auto& l : wrap(title, 1.1 * scale, width - 40)) {
    int base = 0;
    const auto sz = cv::getTextSize(l, cv::FONT_HERSHEY_SIMPLEX, 1.1 * scale, 2, &base);
    text(img, l, cv::Point((width - sz.width) / 2, y), 1.1 * scale, kWhite, 2);
    y += static_cast<int>(44 * scale);
  }
  for (const auto& s : subtitle) {
    int base = 0;
    const auto sz = cv::getTextSize(s, cv::FONT_HERSHEY_SIMPLEX, 0.55 * scale, 1, &base);
    text(img, s, cv::Point((width - sz.width) / 2, y), 0.55 * scale, kGrey, 1);
    y += static_cast<int>(26 * scale);
  }
  return img;
}

}  // namespace startle::video
