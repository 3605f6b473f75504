// Errors that name the file (or other input) and what is wrong with it.
#pragma once

#include <stdexcept>
#include <string>

namespace occ {

// Every library error is an occ::Error whose message reads "<where>: <what>", e.g.
// "gts/scene-0001/abc/labels.npz: member semantics.npy has dtype <f4, expected |u1".
// Libraries throw; only the app turns an Error into an exit status.
class Error : public std::runtime_error {
 public:
  Error(const std::string& where, const std::string& what)
      : std::runtime_error(where.empty() ? what : where + ": " + what), where_(where), what_(what) {}
  const std::string& where() const { return where_; }
  const std::string& problem() const { return what_; }

 private:
  std::string where_;
  std::string what_;
};

}  // namespace occ
