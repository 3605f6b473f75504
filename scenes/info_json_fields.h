// Internal to occ_scenes (not a public header): typed access to the fields of occ_infos.json with
// errors that name the file and the place in it, shared by the two frame dialects
// (dataset_json.cpp: ours; vad_infos.cpp: VAD/OccWorld). Values are simdjson DOM elements of one
// scene at a time (dataset_json.cpp splits the file into scenes with simdjson's On-Demand API).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <simdjson.h>
#include <Eigen/Geometry>

#include "scenes/error.h"

namespace occ::info_json {

using Value = simdjson::dom::element;

// Where in the info file a value sits, e.g. "$.scenes[0] (scene-0001).frames[3] (token ab12)".
// `at` builds the path at once (per scene and frame); `item` and `field` point at their parent
// and build it only when an error is raised, since a nuScenes-sized file has a million boxes
// whose paths would otherwise be strings built for nothing. A lazy context must not outlive
// its parent (they are passed down the call stack only).
struct Context {
  const std::string* file;
  std::string path;
  const Context* parent = nullptr;  // lazy: the parent's path + `name` [+ "[index]"]
  const char* name = nullptr;
  size_t index = SIZE_MAX;

  std::string full_path() const {
    std::string p = parent ? parent->full_path() + path : path;
    if (name) p += name;
    if (index != SIZE_MAX) p += "[" + std::to_string(index) + "]";
    return p;
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw Error(*file, full_path() + ": " + what);
  }
  Context at(const std::string& more) const { return Context{file, full_path() + more}; }
  // `name` must be a string literal (it is kept by pointer).
  Context item(const char* name, size_t i) const { return Context{file, {}, this, name, i}; }
  Context field(const char* name) const { return Context{file, {}, this, name, SIZE_MAX}; }
};

double wrap_angle(double a);  // to [-pi, pi)

// "number", "string", "array", ... for messages.
const char* type_name(Value v);
// The value as compact JSON text, for messages.
std::string dump(Value v);
// The elements of an array (none when `v` is not one: callers check is_array first).
std::vector<Value> elements(Value v);
// The array or object itself, for range-for; only for values checked to be one (is_array,
// is_object): a default-constructed simdjson array or object must not be iterated.
simdjson::dom::array array_of(Value v);
simdjson::dom::object object_of(Value v);
// The field `key` of an object, or nothing when it is absent (or `obj` is not an object).
std::optional<Value> find(Value obj, const char* key);
bool has(Value obj, const char* key);

Value require(Value obj, const char* key, const Context& ctx);
std::string as_string(Value v);  // "" when `v` is not a string: callers check is_string first
std::string string_field(Value obj, const char* key, const Context& ctx);
// A finite number; `null` (how NaN leaves Python's json) and NaN are errors naming `what`.
double finite_number(Value v, const Context& ctx, const char* what);
// Exactly n finite numbers (any count when n == 0).
std::vector<double> numbers(Value v, size_t n, const Context& ctx, const char* what);
// Exactly n finite numbers into out[0..n), without allocating (the per-box fields).
void numbers_into(Value v, double* out, size_t n, const Context& ctx, const char* what);
// A (rows, cols) matrix given as nested lists [[...], ...] or flat [...]; rows = 0 means any.
// Columns from `nullable_from` on may hold null (a NaN that went through Python's json, e.g. an
// unknown box velocity): those read as NaN, for the caller to interpret; other nulls are errors.
struct Matrix {
  size_t rows = 0, cols = 0;
  std::vector<double> values;  // row-major, rows x cols
  bool empty() const { return rows == 0; }
  size_t size() const { return rows; }
  const double* operator[](size_t r) const { return values.data() + r * cols; }
};
Matrix matrix(Value v, size_t rows, size_t cols, const Context& ctx, const char* what,
              size_t nullable_from = SIZE_MAX);
// n booleans (or 0/1 numbers).
std::vector<bool> flags(Value v, size_t n, const Context& ctx, const char* what);
// Translation (x, y, z) and quaternion (w, x, y, z; normalised, must be near unit length).
Eigen::Isometry3d pose_from(const std::vector<double>& t, const std::vector<double>& q_wxyz,
                            const Context& ctx);
// Tokens and scene names are folder names under gts/.
void check_name(const std::string& name, const Context& ctx, const char* what);

}  // namespace occ::info_json
