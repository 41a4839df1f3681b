#include "models/detector/decode.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include "models/detector/detector.hpp"

namespace startle::detector {

std::string shape_string(const cv::Mat& m) {
  std::string s;
  for (int i = 0; i < m.dims; ++i) s += (i ? "x" : "") + std::to_string(m.size[i]);
  return s.empty() ? "(empty)" : s;
}

namespace {

float sigmoid(float x) { return 1.f / (1.f + std::exp(-x)); }

[[noreturn]] void shape_error(const DetectorSpec& spec, const std::vector<cv::Mat>& outs, const std::string& expected) {
  std::string got;
  for (const auto& m : outs) got += (got.empty() ? "" : ", ") + shape_string(m);
  throw DetectorError("model " + spec.model.string() + " (format " + to_string(spec.format) + ", " +
                      std::to_string(spec.class_names.size()) + " classes): outputs [" + got + "] do not fit; expected " +
                      expected);
}

// Rows x cols view of a 2-D or 1xRxC output, or nullptr when it is neither.
const float* as_rows(const cv::Mat& m, int& rows, int& cols) {
  if (m.type() != CV_32F || !m.isContinuous()) return nullptr;
  if (m.dims == 2) {
    rows = m.rows;
    cols = m.cols;
  } else if (m.dims == 3 && m.size[0] == 1) {
    rows = m.size[1];
    cols = m.size[2];
  } else {
    return nullptr;
  }
  return m.ptr<float>();
}

Candidate centre_box(float cx, float cy, float w, float h, float score, int cls) {
  return {cv::Rect2f(cx - w / 2, cy - h / 2, w, h), score, cls};
}

int best_class(const float* scores, int count, float& best) {
  int id = 0;
  best = scores[0];
  for (int c = 1; c < count; ++c)
    if (scores[c] > best) best = scores[id = c];
  return id;
}

std::vector<Candidate> decode_yolov5(const DetectorSpec& spec, const std::vector<cv::Mat>& outs, float thr) {
  const int nc = static_cast<int>(spec.class_names.size());
  int rows = 0, cols = 0;
  const float* d = outs.size() == 1 ? as_rows(outs[0], rows, cols) : nullptr;
  if (!d || cols != 5 + nc) shape_error(spec, outs, "one 1xNx(5+classes) output (cx, cy, w, h, objectness, class scores)");
  std::vector<Candidate> out;
  for (int r = 0; r < rows; ++r) {
    const float* row = d + static_cast<std::size_t>(r) * cols;
    if (row[4] < thr) continue;
    float best = 0;
    const int cls = best_class(row + 5, nc, best);
    const float score = row[4] * best;
    if (score >= thr) out.push_back(centre_box(row[0], row[1], row[2], row[3], score, cls));
  }
  return out;
}

std::vector<Candidate> decode_yolov8(const DetectorSpec& spec, const std::vector<cv::Mat>& outs, float thr) {
  const int nc = static_cast<int>(spec.class_names.size());
  if (outs.size() != 1 || outs[0].dims != 3 || outs[0].size[0] != 1 || outs[0].size[1] != 4 + nc || outs[0].type() != CV_32F)
    shape_error(spec, outs, "one 1x(4+classes)xN output (cx, cy, w, h, class scores; no objectness)");
  const int n = outs[0].size[2];
  const float* d = outs[0].ptr<float>();
  std::vector<Candidate> out;
  for (int i = 0; i < n; ++i) {
    int cls = 0;
    float best = d[4 * n + i];
    for (int c = 1; c < nc; ++c) {
      const float v = d[static_cast<std::size_t>(4 + c) * n + i];
      if (v > best) best = v, cls = c;
    }
    if (best >= thr) out.push_back(centre_box(d[i], d[n + i], d[2 * n + i], d[3 * n + i], best, cls));
  }
  return out;
}

std::vector<Candidate> decode_darknet(const DetectorSpec& spec, const std::vector<cv::Mat>& outs, float thr) {
  const int nc = static_cast<int>(spec.class_names.size());
  if (outs.empty()) shape_error(spec, outs, "Darknet region outputs Mx(5+classes)");
  std::vector<Candidate> out;
  for (const auto& m : outs) {
    int rows = 0, cols = 0;
    const float* d = as_rows(m, rows, cols);
    if (!d || cols != 5 + nc) shape_error(spec, outs, "Darknet region outputs Mx(5+classes), normalised boxes");
    for (int r = 0; r < rows; ++r) {
      const float* row = d + static_cast<std::size_t>(r) * cols;
      float best = 0;
      const int cls = best_class(row + 5, nc, best);  // OpenCV's region layer already multiplied by objectness
      if (best >= thr)
        out.push_back(centre_box(row[0] * spec.input_width, row[1] * spec.input_height, row[2] * spec.input_width,
                                 row[3] * spec.input_height, best, cls));
    }
  }
  return out;
}

std::vector<Candidate> decode_fastestdet(const DetectorSpec& spec, const std::vector<cv::Mat>& outs, float thr) {
  const int nc = static_cast<int>(spec.class_names.size());
  if (outs.size() != 1 || outs[0].dims != 4 || outs[0].size[0] != 1 || outs[0].size[1] != 5 + nc || outs[0].type() != CV_32F)
    shape_error(spec, outs, "one 1x(5+classes)xHxW output");
  const int gh = outs[0].size[2], gw = outs[0].size[3];
  const std::size_t plane = static_cast<std::size_t>(gh) * gw;
  const float* d = outs[0].ptr<float>();
  std::vector<Candidate> out;
  for (int y = 0; y < gh; ++y) {
    for (int x = 0; x < gw; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * gw + x;
      const float obj = d[i];
      int cls = 0;
      float best = d[5 * plane + i];
      for (int c = 1; c < nc; ++c) {
        const float v = d[(5 + c) * plane + i];
        if (v > best) best = v, cls = c;
      }
      const float score = std::pow(std::max(obj, 0.f), 0.6f) * std::pow(std::max(best, 0.f), 0.4f);
      if (score < thr) continue;
      const float cx = (x + std::tanh(d[plane + i])) / gw, cy = (y + std::tanh(d[2 * plane + i])) / gh;
      const float bw = sigmoid(d[3 * plane + i]), bh = sigmoid(d[4 * plane + i]);
      out.push_back(centre_box(cx * spec.input_width, cy * spec.input_height, bw * spec.input_width,
                               bh * spec.input_height, score, cls));
    }
  }
  return out;
}

// Softmax-weighted mean bin over reg_max + 1 bins (distribution focal loss regression).
float dfl_distance(const float* logits, int bins) {
  float mx = logits[0];
  for (int b = 1; b < bins; ++b) mx = std::max(mx, logits[b]);
  float sum = 0, acc = 0;
  for (int b = 0; b < bins; ++b) {
    const float e = std::exp(logits[b] - mx);
    sum += e;
    acc += e * b;
  }
  return acc / sum;
}

}  // namespace

// One level of a GFL head: per cell `nc` class probabilities (sigmoid applied) at `scores` and
// 4 x `bins` side-distribution logits at `reg`, rows `stride_s` and `stride_r` floats apart.
// Multi-label, as NanoDet's own post-processing (GFL): its class scores are independent
// sigmoids, so a cell scores every class it may show, and each class above the threshold is a
// candidate of its own. Keeping only the best class per cell drops e.g. a dog at 0.31 where the
// same cell says cat at 0.56 (class-wise NMS keeps both boxes).
void decode_gfl_level(const float* scores, std::size_t stride_s, const float* reg, std::size_t stride_r, int n, int nc,
                      int class_offset, int bins, int stride, int gw, float thr, std::vector<Candidate>& out) {
  for (int i = 0; i < n; ++i) {
    const float* sc = scores + static_cast<std::size_t>(i) * stride_s;
    float best = 0;
    best_class(sc, nc, best);
    if (best < thr) continue;
    const float cx = (i % gw + 0.5f) * stride, cy = (i / gw + 0.5f) * stride;
    const float* r = reg + static_cast<std::size_t>(i) * stride_r;
    const float l = dfl_distance(r, bins) * stride, t = dfl_distance(r + bins, bins) * stride;
    const float rt = dfl_distance(r + 2 * bins, bins) * stride, b = dfl_distance(r + 3 * bins, bins) * stride;
    const cv::Rect2f box(cx - l, cy - t, l + rt, t + b);
    for (int c = 0; c < nc; ++c)
      if (sc[c] >= thr) out.push_back({box, sc[c], class_offset + c});
  }
}

namespace {

// NanoDet: per stride a 1xNx(classes) score and a 1xNx(4 x bins) distribution output; with a
// trained extra head (spec.extra_head) also per stride an Nx(extra classes + 4 x bins) output
// holding both. Outputs are told apart by their width, levels by their cell count.
std::vector<Candidate> decode_nanodet(const DetectorSpec& spec, const std::vector<cv::Mat>& outs, float thr) {
  const int nc = spec.base_classes(), ne = spec.extra_classes;
  const int bins = spec.reg_max + 1;
  std::string expected = "per stride a 1xNx" + std::to_string(nc) + " class-score and a 1xNx" + std::to_string(4 * bins) +
                         " box-distribution output (N = cells at that stride)";
  if (ne > 0) expected += ", and an Nx" + std::to_string(ne + 4 * bins) + " output of the extra head";
  std::map<int, const cv::Mat*> cls_by_n, reg_by_n, extra_by_n;
  for (const auto& m : outs) {
    int rows = 0, cols = 0;
    if (!as_rows(m, rows, cols)) shape_error(spec, outs, expected);
    if (cols == nc) cls_by_n[rows] = &m;
    else if (cols == 4 * bins) reg_by_n[rows] = &m;
    else if (ne > 0 && cols == ne + 4 * bins) extra_by_n[rows] = &m;
    else shape_error(spec, outs, expected);
  }
  const std::size_t levels = spec.strides.size();
  if (cls_by_n.size() != levels || reg_by_n.size() != levels || (ne > 0 && extra_by_n.size() != levels))
    shape_error(spec, outs, expected);
  std::vector<Candidate> out;
  for (int stride : spec.strides) {
    const int gw = (spec.input_width + stride - 1) / stride, gh = (spec.input_height + stride - 1) / stride;
    const int n = gw * gh;
    if (!cls_by_n.count(n) || !reg_by_n.count(n) || (ne > 0 && !extra_by_n.count(n))) shape_error(spec, outs, expected);
    decode_gfl_level(cls_by_n[n]->ptr<float>(), nc, reg_by_n[n]->ptr<float>(), 4 * bins, n, nc, 0, bins, stride, gw, thr, out);
    if (ne > 0) {
      const float* e = extra_by_n[n]->ptr<float>();
      const std::size_t width = ne + 4 * bins;
      decode_gfl_level(e, width, e + ne, width, n, ne, nc, bins, stride, gw, thr, out);
    }
  }
  return out;
}

}  // namespace

std::vector<Candidate> decode_outputs(const DetectorSpec& spec, const std::vector<cv::Mat>& outputs, float threshold) {
  switch (spec.format) {
    case ModelFormat::yolov5: return decode_yolov5(spec, outputs, threshold);
    case ModelFormat::yolov8: return decode_yolov8(spec, outputs, threshold);
    case ModelFormat::darknet: return decode_darknet(spec, outputs, threshold);
    case ModelFormat::fastestdet: return decode_fastestdet(spec, outputs, threshold);
    case ModelFormat::nanodet: return decode_nanodet(spec, outputs, threshold);
  }
  throw DetectorError("unknown model format");
}

}  // namespace startle::detector
