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
struct Context {
  const std::string* file;
  std::string path;
  [[noreturn]] void fail(const std::string& what) const { throw Error(*file, path + ": " + what); }
  Context at(const std::string& more) const { return Context{file, path + more}; }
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
// A (rows, cols) matrix given as nested lists [[...], ...] or flat [...]; rows = 0 means any.
// Columns from `nullable_from` on may hold null (a NaN that went through Python's json, e.g. an
// unknown box velocity): those read as NaN, for the caller to interpret; other nulls are errors.
std::vector<std::vector<double>> matrix(Value v, size_t rows, size_t cols, const Context& ctx,
                                        const char* what, size_t nullable_from = SIZE_MAX);
// n booleans (or 0/1 numbers).
std::vector<bool> flags(Value v, size_t n, const Context& ctx, const char* what);
// Translation (x, y, z) and quaternion (w, x, y, z; normalised, must be near unit length).
Eigen::Isometry3d pose_from(const std::vector<double>& t, const std::vector<double>& q_wxyz,
                            const Context& ctx);
// Tokens and scene names are folder names under gts/.
void check_name(const std::string& name, const Context& ctx, const char* what);

}  // namespace occ::info_json
