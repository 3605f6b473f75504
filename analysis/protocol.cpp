#include "analysis/protocol.h"

#include "scenes/error.h"

namespace occ {

std::string SampleRef::label() const {
  return scene->name + "/" + current().token;
}

std::vector<SampleRef> scene_samples(const Scene& scene, const ForecastProtocol& p) {
  if (p.history_frames < 1 || p.horizon < 1)
    throw Error("forecast protocol", "history_frames and horizon must be at least 1");
  std::vector<SampleRef> out;
  const int n = int(scene.frames.size());
  for (int f = p.history_frames - 1; f + p.horizon < n; ++f) out.push_back({&scene, f});
  return out;
}

std::vector<SampleRef> split_samples(const Dataset& dataset, std::string_view split,
                                     const ForecastProtocol& p) {
  std::vector<SampleRef> out;
  for (const Scene* s : dataset.split(split)) {
    auto v = scene_samples(*s, p);
    out.insert(out.end(), v.begin(), v.end());
  }
  return out;
}

}  // namespace occ
