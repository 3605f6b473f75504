// Shader sources: the compiled-in copies match shaders/, and a broken shader file is reported
// with its name instead of crashing.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "render/gl/shader_library.h"
#include "render/renderer.h"
#include "render_gl_fixtures.h"
#include "scenes/error.h"

namespace occ {
namespace {

namespace fs = std::filesystem;

// Restores OCC_SHADER_DIR when a test is done with it.
class ShaderDirOverride {
 public:
  explicit ShaderDirOverride(const fs::path& dir) { setenv("OCC_SHADER_DIR", dir.c_str(), 1); }
  ~ShaderDirOverride() { unsetenv("OCC_SHADER_DIR"); }
};

std::string read_text(const fs::path& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(GlShaders, CompiledInCopiesMatchTheSourceFolder) {
  const fs::path source_dir = fs::path(OCC_SOURCE_DIR) / "shaders";
  int modules = 0;
  for (const auto& entry : fs::directory_iterator(source_dir)) {
    if (entry.path().extension() != ".glsl") continue;
    ++modules;
    const std::string name = entry.path().filename().string();
    EXPECT_EQ(read_text(entry.path()), gl::compiled_in_shader_source(name))
        << name << " (rebuild to re-embed)";
    // The run-time copy next to the binaries (bin/shaders/) is the same file.
    const fs::path copy = fs::path(OCC_BINARY_DIR) / "bin/shaders" / name;
    EXPECT_EQ(read_text(entry.path()), read_text(copy)) << copy;
  }
  EXPECT_GE(modules, 8);
}

TEST(GlShaders, BrokenShaderFileIsAClearError) {
  const fs::path dir = test::test_output_dir() / "broken_shaders";
  fs::remove_all(dir);
  fs::copy(fs::path(OCC_SOURCE_DIR) / "shaders", dir);
  std::ofstream(dir / "lit_fs.glsl", std::ios::app) << "\nthis is not glsl;\n";
  ShaderDirOverride override_dir(dir);
  try {
    create_renderer(Backend::GL);
    FAIL() << "a broken shader must not compile";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("lit_fs.glsl"), std::string::npos) << e.what();
  }
}

TEST(GlShaders, MissingShaderFolderIsAClearError) {
  ShaderDirOverride override_dir(test::test_output_dir() / "does_not_exist");
  try {
    create_renderer(Backend::GL);
    FAIL() << "a missing shader folder must be reported";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("does_not_exist"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace occ
