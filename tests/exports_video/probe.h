// ffprobe from tests: stream facts of a video file as key=value pairs (empty when ffprobe is
// missing, so callers GTEST_SKIP).
#pragma once

#include <cstdio>
#include <map>
#include <string>

namespace occ::test {

inline bool have_tool(const char* name) {
  const std::string cmd = std::string("command -v ") + name + " >/dev/null 2>&1";
  return std::system(cmd.c_str()) == 0;
}

inline std::string run_capture(const std::string& cmd) {
  std::string out;
  if (FILE* p = popen(cmd.c_str(), "r")) {
    char buf[4096];
    size_t n;
    while ((n = fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
    pclose(p);
  }
  return out;
}

// codec_name, pix_fmt, width, height, nb_read_frames of the first video stream.
inline std::map<std::string, std::string> probe_video(const std::string& path) {
  const std::string out = run_capture(
      "ffprobe -v error -count_frames -select_streams v:0 -show_entries "
      "stream=codec_name,pix_fmt,width,height,nb_read_frames -of default=noprint_wrappers=1 '" +
      path + "' 2>/dev/null");
  std::map<std::string, std::string> kv;
  size_t start = 0;
  while (start < out.size()) {
    size_t end = out.find('\n', start);
    if (end == std::string::npos) end = out.size();
    const std::string line = out.substr(start, end - start);
    const size_t eq = line.find('=');
    if (eq != std::string::npos) kv[line.substr(0, eq)] = line.substr(eq + 1);
    start = end + 1;
  }
  return kv;
}

}  // namespace occ::test
