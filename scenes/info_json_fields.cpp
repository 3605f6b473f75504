// Typed, checked access to occ_infos.json fields (info_json_fields.h).
#include "scenes/info_json_fields.h"

#include <cmath>

namespace occ::info_json {

double wrap_angle(double a) {
  a = std::fmod(a + M_PI, 2 * M_PI);
  if (a < 0) a += 2 * M_PI;
  return a - M_PI;
}

const json& require(const json& obj, const char* key, const Context& ctx) {
  auto it = obj.find(key);
  if (it == obj.end()) ctx.fail(std::string("missing field '") + key + "'");
  return *it;
}

double finite_number(const json& v, const Context& ctx, const char* what) {
  if (v.is_null()) ctx.fail(std::string(what) + " is NaN or null");
  if (!v.is_number()) ctx.fail(std::string(what) + " must be a number, found " + v.type_name());
  double d = v.get<double>();
  if (!std::isfinite(d)) ctx.fail(std::string(what) + " is NaN or infinite");
  return d;
}

namespace {

// Like numbers(), but entry i may be null (-> NaN) when i % period >= nullable_from.
std::vector<double> numbers_with_nulls(const json& v, size_t n, const Context& ctx,
                                       const char* what, size_t period, size_t nullable_from) {
  if (!v.is_array()) ctx.fail(std::string(what) + " must be a list of numbers");
  if (n != 0 && v.size() != n)
    ctx.fail(std::string(what) + " has " + std::to_string(v.size()) + " values, expected " +
             std::to_string(n));
  std::vector<double> out;
  out.reserve(v.size());
  for (size_t i = 0; i < v.size(); ++i)
    out.push_back(v[i].is_null() && i % period >= nullable_from ? std::nan("")
                                                                : finite_number(v[i], ctx, what));
  return out;
}

}  // namespace

std::vector<double> numbers(const json& v, size_t n, const Context& ctx, const char* what) {
  return numbers_with_nulls(v, n, ctx, what, 1, SIZE_MAX);
}

std::vector<std::vector<double>> matrix(const json& v, size_t rows, size_t cols, const Context& ctx,
                                        const char* what, size_t nullable_from) {
  if (!v.is_array()) ctx.fail(std::string(what) + " must be a list");
  std::vector<std::vector<double>> out;
  if (!v.empty() && !v[0].is_array()) {
    std::vector<double> flat = numbers_with_nulls(v, 0, ctx, what, cols, nullable_from);
    if (flat.size() % cols)
      ctx.fail(std::string(what) + " has " + std::to_string(flat.size()) +
               " values, not a multiple of " + std::to_string(cols));
    for (size_t r = 0; r < flat.size() / cols; ++r)
      out.emplace_back(flat.begin() + long(r * cols), flat.begin() + long((r + 1) * cols));
  } else {
    for (const auto& row : v)
      out.push_back(numbers_with_nulls(row, cols, ctx, what, cols, nullable_from));
  }
  if (rows != 0 && out.size() != rows)
    ctx.fail(std::string(what) + " has " + std::to_string(out.size()) + " rows, expected " +
             std::to_string(rows));
  return out;
}

std::vector<bool> flags(const json& v, size_t n, const Context& ctx, const char* what) {
  if (!v.is_array()) ctx.fail(std::string(what) + " must be a list");
  if (v.size() != n)
    ctx.fail(std::string(what) + " has " + std::to_string(v.size()) + " entries, expected " +
             std::to_string(n));
  std::vector<bool> out;
  for (const auto& f : v) {
    if (f.is_boolean())
      out.push_back(f.get<bool>());
    else if (f.is_number())
      out.push_back(f.get<double>() != 0);
    else
      ctx.fail(std::string(what) + " entries must be booleans or 0/1");
  }
  return out;
}

Eigen::Isometry3d pose_from(const std::vector<double>& t, const std::vector<double>& q_wxyz,
                            const Context& ctx) {
  Eigen::Quaterniond q(q_wxyz[0], q_wxyz[1], q_wxyz[2], q_wxyz[3]);
  double norm = q.norm();
  if (!(norm > 0.5 && norm < 1.5))
    ctx.fail("rotation quaternion has norm " + std::to_string(norm) + ", expected 1");
  q.normalize();
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = q.toRotationMatrix();
  pose.translation() = Eigen::Vector3d(t[0], t[1], t[2]);
  return pose;
}

void check_name(const std::string& name, const Context& ctx, const char* what) {
  if (name.empty() || name == "." || name == ".." || name.find('/') != std::string::npos ||
      name.find('\\') != std::string::npos)
    ctx.fail(std::string(what) + " '" + name + "' cannot be used as a folder name");
}

std::string string_field(const json& obj, const char* key, const Context& ctx) {
  const json& v = require(obj, key, ctx);
  if (!v.is_string()) ctx.fail(std::string("'") + key + "' must be a string");
  return v.get<std::string>();
}

}  // namespace occ::info_json
