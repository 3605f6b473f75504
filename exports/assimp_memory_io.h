// An assimp IOSystem that keeps every file an exporter writes in memory, so that an export can
// be committed atomically afterwards: glTF's .bin and OBJ's .mtl sidecars are written by the
// exporter itself under names derived from the main file, which we cannot know in advance.
// Private to exports/ (assimp types never leave this folder).
#pragma once

#include <map>
#include <string>

#include <assimp/IOStream.hpp>
#include <assimp/IOSystem.hpp>

namespace occ::detail {

class MemoryIOSystem : public Assimp::IOSystem {
 public:
  // File name as the exporter opened it -> bytes written, filled in when a stream is closed.
  const std::map<std::string, std::string>& files() const { return files_; }

  bool Exists(const char* path) const override;
  char getOsSeparator() const override { return '/'; }
  Assimp::IOStream* Open(const char* path, const char* mode = "rb") override;
  void Close(Assimp::IOStream* stream) override;

 private:
  std::map<std::string, std::string> files_;
};

}  // namespace occ::detail
