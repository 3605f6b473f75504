// Typed, checked access to occ_infos.json fields (info_json_fields.h).
#include "scenes/info_json_fields.h"

#include <cmath>

namespace occ::info_json {

double wrap_angle(double a) {
  a = std::fmod(a + M_PI, 2 * M_PI);
  if (a < 0) a += 2 * M_PI;
  return a - M_PI;
}

const char* type_name(Value v) {
  switch (v.type()) {
    case simdjson::dom::element_type::ARRAY:
      return "array";
    case simdjson::dom::element_type::OBJECT:
      return "object";
    case simdjson::dom::element_type::STRING:
      return "string";
    case simdjson::dom::element_type::BOOL:
      return "boolean";
    case simdjson::dom::element_type::NULL_VALUE:
      return "null";
    default:
      return "number";
  }
}

std::string dump(Value v) {
  return simdjson::minify(v);
}

std::vector<Value> elements(Value v) {
  std::vector<Value> out;
  simdjson::dom::array a;
  if (v.get_array().get(a)) return out;
  for (Value e : a) out.push_back(e);
  return out;
}

simdjson::dom::array array_of(Value v) {
  simdjson::dom::array a;
  if (v.get_array().get(a)) return {};
  return a;
}

simdjson::dom::object object_of(Value v) {
  simdjson::dom::object o;
  if (v.get_object().get(o)) return {};
  return o;
}

std::optional<Value> find(Value obj, const char* key) {
  Value v;
  if (!obj.is_object() || object_of(obj).at_key(key).get(v)) return std::nullopt;
  return v;
}

bool has(Value obj, const char* key) {
  return find(obj, key).has_value();
}

Value require(Value obj, const char* key, const Context& ctx) {
  auto v = find(obj, key);
  if (!v) ctx.fail(std::string("missing field '") + key + "'");
  return *v;
}

std::string as_string(Value v) {
  std::string_view s;
  if (v.get_string().get(s)) return {};
  return std::string(s);
}

double finite_number(Value v, const Context& ctx, const char* what) {
  if (v.is_null()) ctx.fail(std::string(what) + " is NaN or null");
  double d;
  if (v.get_double().get(d))
    ctx.fail(std::string(what) + " must be a number, found " + type_name(v));
  if (!std::isfinite(d)) ctx.fail(std::string(what) + " is NaN or infinite");
  return d;
}

namespace {

// Like numbers(), but entry i may be null (-> NaN) when i % period >= nullable_from; appends
// to `out`.
void numbers_with_nulls(Value v, size_t n, const Context& ctx, const char* what, size_t period,
                        size_t nullable_from, std::vector<double>& out) {
  simdjson::dom::array a;
  if (v.get_array().get(a)) ctx.fail(std::string(what) + " must be a list of numbers");
  const size_t size = a.size();
  if (n != 0 && size != n)
    ctx.fail(std::string(what) + " has " + std::to_string(size) + " values, expected " +
             std::to_string(n));
  size_t i = 0;
  for (Value e : a) {
    double d;
    if (!e.get_double().get(d) && std::isfinite(d))  // the common case first
      out.push_back(d);
    else if (e.is_null() && i % period >= nullable_from)
      out.push_back(std::nan(""));
    else
      out.push_back(finite_number(e, ctx, what));  // fails, naming what is wrong
    ++i;
  }
}

}  // namespace

std::vector<double> numbers(Value v, size_t n, const Context& ctx, const char* what) {
  std::vector<double> out;
  out.reserve(n);
  numbers_with_nulls(v, n, ctx, what, 1, SIZE_MAX, out);
  return out;
}

void numbers_into(Value v, double* out, size_t n, const Context& ctx, const char* what) {
  simdjson::dom::array a;
  if (v.get_array().get(a)) ctx.fail(std::string(what) + " must be a list of numbers");
  size_t i = 0;
  for (Value e : a) {
    if (i == n) break;
    double d;
    if (e.get_double().get(d) || !std::isfinite(d)) finite_number(e, ctx, what);  // fails
    out[i++] = d;
  }
  if (i != n || a.size() != n)
    ctx.fail(std::string(what) + " has " + std::to_string(a.size()) + " values, expected " +
             std::to_string(n));
}

Matrix matrix(Value v, size_t rows, size_t cols, const Context& ctx, const char* what,
              size_t nullable_from) {
  simdjson::dom::array a;
  if (v.get_array().get(a)) ctx.fail(std::string(what) + " must be a list");
  Matrix out;
  out.cols = cols;
  Value first;
  if (!a.at(0).get(first) && !first.is_array()) {
    numbers_with_nulls(v, 0, ctx, what, cols, nullable_from, out.values);
    if (out.values.size() % cols)
      ctx.fail(std::string(what) + " has " + std::to_string(out.values.size()) +
               " values, not a multiple of " + std::to_string(cols));
    out.rows = out.values.size() / cols;
  } else {
    out.values.reserve(a.size() * cols);
    for (Value row : a) {
      numbers_with_nulls(row, cols, ctx, what, cols, nullable_from, out.values);
      ++out.rows;
    }
  }
  if (rows != 0 && out.rows != rows)
    ctx.fail(std::string(what) + " has " + std::to_string(out.rows) + " rows, expected " +
             std::to_string(rows));
  return out;
}

std::vector<bool> flags(Value v, size_t n, const Context& ctx, const char* what) {
  if (!v.is_array()) ctx.fail(std::string(what) + " must be a list");
  const simdjson::dom::array a = array_of(v);
  if (a.size() != n)
    ctx.fail(std::string(what) + " has " + std::to_string(a.size()) + " entries, expected " +
             std::to_string(n));
  std::vector<bool> out;
  for (Value f : a) {
    bool b;
    double d;
    if (!f.get_bool().get(b))
      out.push_back(b);
    else if (!f.get_double().get(d))
      out.push_back(d != 0);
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

std::string string_field(Value obj, const char* key, const Context& ctx) {
  Value v = require(obj, key, ctx);
  if (!v.is_string()) ctx.fail(std::string("'") + key + "' must be a string");
  return as_string(v);
}

}  // namespace occ::info_json
