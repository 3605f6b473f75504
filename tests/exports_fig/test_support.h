// Helpers shared by the figure and mesh tests: a scratch folder per test, XML parsing of SVG
// output (expat), external tools that may be absent.
#pragma once

#include <cstdio>
#include <filesystem>
#include <map>
#include <string>

#include <expat.h>
#include <gtest/gtest.h>

#include "scenes/atomic_file.h"

namespace occ::test {

// OCC_BINARY_DIR/test_outputs/exports_fig/<name>, emptied first: outputs stay for a person to look at.
inline std::filesystem::path scratch_dir(const std::string& name) {
  std::filesystem::path dir = std::filesystem::path(OCC_BINARY_DIR) / "test_outputs" / "exports_fig" / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// Element name -> count, or nullopt-like empty map with ok=false when the file is not well-formed.
struct XmlSummary {
  bool well_formed = false;
  std::string error;
  std::string root;
  std::map<std::string, int> elements;
};

inline XmlSummary parse_xml(const std::filesystem::path& path) {
  XmlSummary s;
  std::string text = read_file(path);
  XML_Parser p = XML_ParserCreate(nullptr);
  XML_SetUserData(p, &s);
  XML_SetStartElementHandler(p, [](void* user, const XML_Char* name, const XML_Char**) {
    auto* summary = static_cast<XmlSummary*>(user);
    if (summary->root.empty()) summary->root = name;
    summary->elements[name]++;
  });
  s.well_formed = XML_Parse(p, text.data(), int(text.size()), 1) == XML_STATUS_OK;
  if (!s.well_formed) s.error = XML_ErrorString(XML_GetErrorCode(p));
  XML_ParserFree(p);
  return s;
}

inline bool have_program(const std::string& name) {
  return std::system(("command -v " + name + " >/dev/null 2>&1").c_str()) == 0;
}

// Runs a shell command, returns its exit status and (optionally) its stdout.
inline int run_command(const std::string& command, std::string* output = nullptr) {
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (!pipe) return -1;
  char buf[4096];
  std::string out;
  while (size_t n = fread(buf, 1, sizeof buf, pipe)) out.append(buf, n);
  int status = pclose(pipe);
  if (output) *output = out;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace occ::test
