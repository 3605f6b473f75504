#include "language/actions.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <nlohmann/json.hpp>

#include "language/internal/digest.h"
#include "scenes/atomic_file.h"
#include "scenes/error.h"

namespace occ::language {
namespace {

using nlohmann::json;

bool finite(const Eigen::Vector2d& p) {
  return std::isfinite(p.x()) && std::isfinite(p.y());
}

// Index of the centre nearest to v (ties go to the lower bin); centres sorted.
int nearest(const std::vector<double>& c, double v) {
  const auto it = std::lower_bound(c.begin(), c.end(), v);
  if (it == c.begin()) return 0;
  if (it == c.end()) return int(c.size()) - 1;
  const int hi = int(it - c.begin());
  return (v - c[size_t(hi - 1)] <= c[size_t(hi)] - v) ? hi - 1 : hi;
}

// Start centres: N evenly spaced quantiles of the distinct values; with fewer distinct values
// than N, the distinct values themselves plus midpoints of the widest gaps (so the centres are
// strictly increasing and every one is used).
std::vector<double> initial_centres(const std::vector<double>& sorted, int n) {
  std::vector<double> distinct;
  for (double v : sorted)
    if (distinct.empty() || v != distinct.back()) distinct.push_back(v);
  std::vector<double> c;
  if (int(distinct.size()) >= n) {
    for (int i = 0; i < n; ++i) {
      const double q = (i + 0.5) / n;
      c.push_back(sorted[std::min(sorted.size() - 1, size_t(q * double(sorted.size())))]);
    }
    // Equal quantiles (a heavy value) -> spread over the distinct values instead.
    if (std::adjacent_find(c.begin(), c.end()) != c.end()) {
      c.clear();
      for (int i = 0; i < n; ++i)
        c.push_back(
            distinct[size_t(double(i) * double(distinct.size() - 1) / double(n - 1) + 0.5)]);
      if (std::adjacent_find(c.begin(), c.end()) != c.end()) {
        c.clear();
        for (int i = 0; i < n; ++i) c.push_back(distinct[size_t(i) * distinct.size() / size_t(n)]);
      }
    }
    return c;
  }
  c = distinct;
  if (c.size() == 1) c.push_back(c[0] + 1e-3);  // one value: a second bin just above it
  while (int(c.size()) < n) {
    size_t widest = 0;
    for (size_t i = 1; i + 1 < c.size(); ++i)
      if (c[i + 1] - c[i] > c[widest + 1] - c[widest]) widest = i;
    const double mid = 0.5 * (c[widest] + c[widest + 1]);
    if (mid > c[widest] && mid < c[widest + 1])
      c.insert(c.begin() + long(widest) + 1, mid);
    else  // values a few ulps apart (one value up to rounding): no room between, a bin above
      c.push_back(c.back() + 1e-3);
  }
  return c;
}

// Lloyd's algorithm in 1-D on sorted data: cells are the intervals between midpoints, so each
// iteration is a pass of prefix sums. Centres stay strictly increasing (each moves to the mean of
// its own, disjoint cell; an empty cell keeps its centre; and where rounding would make two equal,
// the iteration stops).
std::vector<double> kmeans_1d(std::vector<double> v, int n) {
  std::sort(v.begin(), v.end());
  std::vector<double> c = initial_centres(v, n);
  for (int iter = 0; iter < 200; ++iter) {
    std::vector<double> next = c;
    size_t begin = 0;
    double moved = 0;
    for (int k = 0; k < n; ++k) {
      size_t end = v.size();
      if (k + 1 < n) {
        const double boundary = 0.5 * (c[size_t(k)] + c[size_t(k) + 1]);
        // Ties go to the lower bin, as nearest() does.
        end = size_t(std::upper_bound(v.begin() + long(begin), v.end(), boundary) - v.begin());
      }
      if (end > begin) {
        // Summed relative to the cell's first value and clamped into the cell, so rounding can
        // never move a centre onto or past a neighbour's cell.
        double sum = 0;
        for (size_t i = begin; i < end; ++i) sum += v[i] - v[begin];
        next[size_t(k)] = std::clamp(v[begin] + sum / double(end - begin), v[begin], v[end - 1]);
      }
      moved = std::max(moved, std::abs(next[size_t(k)] - c[size_t(k)]));
      begin = end;
    }
    // Values a few ulps apart can put two centres on the same double (a midpoint rounds onto
    // one of them): keep the last strictly increasing centres then.
    for (size_t k = 1; k < next.size(); ++k)
      if (!(next[k] > next[k - 1])) return c;
    c = std::move(next);
    if (moved < 1e-9) break;
  }
  return c;
}

void check_axis(const std::vector<double>& c, double lo, double hi, const char* axis,
                const std::string& where) {
  if (c.size() < 2) throw Error(where, std::string("axis ") + axis + " needs at least 2 bins");
  for (size_t i = 0; i < c.size(); ++i) {
    if (!std::isfinite(c[i]))
      throw Error(where,
                  std::string("axis ") + axis + " bin " + std::to_string(i) + " is not finite");
    if (i && !(c[i] > c[i - 1]))
      throw Error(where, std::string("axis ") + axis + " bins are not strictly increasing at " +
                             std::to_string(i));
  }
  if (!std::isfinite(lo) || !std::isfinite(hi) || lo > c.front() || hi < c.back())
    throw Error(where, std::string("axis ") + axis + " range does not contain its bins");
}

int encode_axis(const std::vector<double>& c, double lo, double hi, double v, int& clamped) {
  if (v < lo || v > hi) ++clamped;
  return nearest(c, std::clamp(v, lo, hi));
}

}  // namespace

std::string ActionBins::fingerprint() const {
  std::string s;
  char buf[40];
  for (const auto* axis : {&x, &y}) {
    for (double v : *axis) {
      std::snprintf(buf, sizeof buf, "%.17g,", v);
      s += buf;
    }
    s += ';';
  }
  for (double v : {x_min, x_max, y_min, y_max}) {
    std::snprintf(buf, sizeof buf, "%.17g,", v);
    s += buf;
  }
  return internal::fnv1a64_hex(s);
}

void check_action_bins(const ActionBins& b, const std::string& where) {
  check_axis(b.x, b.x_min, b.x_max, "x", where);
  check_axis(b.y, b.y_min, b.y_max, "y", where);
  if (b.x.size() != b.y.size())
    throw Error(where, "x has " + std::to_string(b.x.size()) + " bins but y has " +
                           std::to_string(b.y.size()));
}

std::vector<Eigen::Vector2d> ego_step_offsets(const Dataset& dataset, const std::string& split,
                                              const std::string& where) {
  std::vector<Eigen::Vector2d> out;
  for (const Scene* scene : dataset.split(split)) {
    for (const Frame& f : scene->frames) {
      const Trajectory& tr = f.ego_future;
      Eigen::Vector2d prev = Eigen::Vector2d::Zero();
      for (size_t t = 0; t < tr.points.size(); ++t) {
        if (t < tr.valid.size() && !tr.valid[t]) break;  // the rest is past the scene's end
        if (!finite(tr.points[t]))
          throw Error(where, "scene " + scene->name + " frame " + f.token + ": ego future step " +
                                 std::to_string(t + 1) + " is not finite");
        out.push_back(tr.points[t] - prev);
        prev = tr.points[t];
      }
    }
  }
  if (out.empty())
    throw Error(where, "split '" + split + "' has no valid ego future to fit action bins on");
  return out;
}

ActionBins fit_action_bins(const std::vector<Eigen::Vector2d>& offsets, int bins,
                           const std::string& where) {
  if (bins < 2) throw Error(where, "--bins must be at least 2, got " + std::to_string(bins));
  if (offsets.empty()) throw Error(where, "no displacement to fit action bins on");
  std::vector<double> xs, ys;
  xs.reserve(offsets.size());
  ys.reserve(offsets.size());
  for (size_t i = 0; i < offsets.size(); ++i) {
    if (!finite(offsets[i]))
      throw Error(where, "displacement " + std::to_string(i) + " is not finite");
    xs.push_back(offsets[i].x());
    ys.push_back(offsets[i].y());
  }
  ActionBins b;
  b.x_min = *std::min_element(xs.begin(), xs.end());
  b.x_max = *std::max_element(xs.begin(), xs.end());
  b.y_min = *std::min_element(ys.begin(), ys.end());
  b.y_max = *std::max_element(ys.begin(), ys.end());
  b.x = kmeans_1d(std::move(xs), bins);
  b.y = kmeans_1d(std::move(ys), bins);
  // The range reaches half an end gap beyond the data (and always covers the bins, which a
  // single-valued axis's helper bin may not): error feedback can push a step slightly past the
  // data's extremes without that counting as a clamp.
  auto widen = [](const std::vector<double>& c, double& lo, double& hi) {
    lo = std::min(lo, c.front()) - 0.5 * (c[1] - c[0]);
    hi = std::max(hi, c.back()) + 0.5 * (c[c.size() - 1] - c[c.size() - 2]);
  };
  widen(b.x, b.x_min, b.x_max);
  widen(b.y, b.y_min, b.y_max);
  b.samples = offsets.size();
  check_action_bins(b, where);
  return b;
}

EncodedActions encode_waypoints(const ActionBins& b, const std::vector<Eigen::Vector2d>& waypoints,
                                const std::string& where) {
  const int n = b.bins_per_axis();
  if (n < 2 || b.y.size() != b.x.size()) throw Error(where, "action bins are empty or unequal");
  EncodedActions out;
  out.tokens.reserve(2 * waypoints.size());
  Eigen::Vector2d decoded = Eigen::Vector2d::Zero();
  for (size_t t = 0; t < waypoints.size(); ++t) {
    if (!finite(waypoints[t]))
      throw Error(where, "waypoint " + std::to_string(t + 1) + " is not finite (NaN or inf)");
    // Error feedback: quantise what is left to reach the true waypoint from the decoded one.
    const Eigen::Vector2d step = waypoints[t] - decoded;
    const int ix = encode_axis(b.x, b.x_min, b.x_max, step.x(), out.clamped);
    const int iy = encode_axis(b.y, b.y_min, b.y_max, step.y(), out.clamped);
    out.tokens.push_back(ix);
    out.tokens.push_back(n + iy);
    decoded += Eigen::Vector2d(b.x[size_t(ix)], b.y[size_t(iy)]);
  }
  return out;
}

std::vector<Eigen::Vector2d> decode_waypoints(const ActionBins& b, const std::vector<int>& tokens,
                                              const std::string& where) {
  const int n = b.bins_per_axis();
  if (tokens.size() % 2)
    throw Error(where, "action tokens come in (x, y) pairs, got " + std::to_string(tokens.size()));
  std::vector<Eigen::Vector2d> out;
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  for (size_t i = 0; i < tokens.size(); i += 2) {
    const int tx = tokens[i], ty = tokens[i + 1];
    if (tx < 0 || tx >= n)
      throw Error(where, "token " + std::to_string(i) + " (" + std::to_string(tx) +
                             ") is not an x bin in [0, " + std::to_string(n) + ")");
    if (ty < n || ty >= 2 * n)
      throw Error(where, "token " + std::to_string(i + 1) + " (" + std::to_string(ty) +
                             ") is not a y bin in [" + std::to_string(n) + ", " +
                             std::to_string(2 * n) + ")");
    sum += Eigen::Vector2d(b.x[size_t(tx)], b.y[size_t(ty - n)]);
    out.push_back(sum);
  }
  return out;
}

EncodedActions encode_trajectory(const ActionBins& b, const Trajectory& tr,
                                 const std::string& where) {
  if (tr.frame != CoordFrame::Ego)
    throw Error(where, "action tokens encode ego-frame trajectories, got " +
                           std::string(coord_frame_name(tr.frame)));
  std::vector<Eigen::Vector2d> pts;
  for (size_t t = 0; t < tr.points.size(); ++t) {
    if (t < tr.valid.size() && !tr.valid[t]) break;
    pts.push_back(tr.points[t]);
  }
  return encode_waypoints(b, pts, where);
}

Trajectory decode_trajectory(const ActionBins& b, const std::vector<int>& tokens,
                             const std::string& where) {
  Trajectory tr;
  tr.frame = CoordFrame::Ego;
  tr.points = decode_waypoints(b, tokens, where);
  tr.valid.assign(tr.points.size(), true);
  return tr;
}

ActionRoundTrip measure_round_trip(const ActionBins& b, const Dataset& dataset,
                                   const std::string& split, const std::string& where) {
  ActionRoundTrip r;
  std::array<double, 3> sum{};
  for (const Scene* scene : dataset.split(split)) {
    for (const Frame& f : scene->frames) {
      const std::string at = where + ": scene " + scene->name + " frame " + f.token;
      const EncodedActions enc = encode_trajectory(b, f.ego_future, at);
      const std::vector<Eigen::Vector2d> dec = decode_waypoints(b, enc.tokens, at);
      r.clamped += size_t(enc.clamped);
      ++r.trajectories;
      for (int h = 0; h < 3; ++h) {
        const size_t t = size_t(2 * h + 1);  // steps 2, 4, 6 = 1, 2, 3 s
        if (t >= dec.size()) continue;
        const double e = (dec[t] - f.ego_future.points[t]).norm();
        sum[size_t(h)] += e;
        r.max[size_t(h)] = std::max(r.max[size_t(h)], e);
        ++r.count[size_t(h)];
      }
    }
  }
  for (int h = 0; h < 3; ++h)
    r.mean[size_t(h)] = r.count[size_t(h)] ? sum[size_t(h)] / double(r.count[size_t(h)]) : NAN;
  return r;
}

void write_action_bins(const std::filesystem::path& path, const ActionBins& b) {
  check_action_bins(b, path.string());
  json j;
  j["format"] = "occllama-action-bins";
  j["format_version"] = 1;
  j["frame"] = "ego (x forward, y left, metres), per-step displacement";
  j["bins_per_axis"] = b.bins_per_axis();
  j["x"] = {{"min", b.x_min}, {"max", b.x_max}, {"centres", b.x}};
  j["y"] = {{"min", b.y_min}, {"max", b.y_max}, {"centres", b.y}};
  j["dataset"] = b.dataset;
  j["split"] = b.split;
  j["samples"] = b.samples;
  j["fingerprint"] = b.fingerprint();
  write_text_atomic(path, j.dump(1) + "\n");
}

ActionBins read_action_bins(const std::filesystem::path& path) {
  const std::string where = path.string();
  json j;
  try {
    j = json::parse(read_file(path));
  } catch (const json::exception& e) {
    throw Error(where, std::string("not valid JSON: ") + e.what());
  }
  ActionBins b;
  try {
    if (!j.is_object() || j.value("format", "") != "occllama-action-bins")
      throw Error(where, "not an action-bins file (format is not occllama-action-bins)");
    if (j.at("format_version").get<int>() != 1)
      throw Error(where, "unsupported format_version " + j.at("format_version").dump());
    b.x = j.at("x").at("centres").get<std::vector<double>>();
    b.y = j.at("y").at("centres").get<std::vector<double>>();
    b.x_min = j.at("x").at("min").get<double>();
    b.x_max = j.at("x").at("max").get<double>();
    b.y_min = j.at("y").at("min").get<double>();
    b.y_max = j.at("y").at("max").get<double>();
    b.dataset = j.value("dataset", "");
    b.split = j.value("split", "");
    b.samples = j.value("samples", size_t(0));
    if (j.at("bins_per_axis").get<int>() != int(b.x.size()))
      throw Error(where, "bins_per_axis disagrees with the number of x centres");
  } catch (const json::exception& e) {
    throw Error(where, std::string("malformed action-bins file: ") + e.what());
  }
  check_action_bins(b, where);
  if (j.contains("fingerprint") && j["fingerprint"] != b.fingerprint())
    throw Error(where, "fingerprint does not match the centres (edited or corrupt file)");
  return b;
}

}  // namespace occ::language
