#include "render/gl/shader_library.h"

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "render/gl/embedded_shaders.h"
#include "scenes/error.h"

namespace occ::gl {
namespace {

namespace fs = std::filesystem;

fs::path executable_dir() {
  std::error_code ec;
  fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : exe.parent_path();
}

// The folder modules are read from, or empty for the compiled-in copies. Decided once per call
// so a half-present folder never mixes versions within one program.
fs::path shader_dir() {
  if (const char* env = std::getenv("OCC_SHADER_DIR"); env != nullptr && *env != '\0')
    return fs::path(env);
  fs::path next_to_binary = executable_dir() / "shaders";
  std::error_code ec;
  if (fs::is_regular_file(next_to_binary / "lighting.glsl", ec)) return next_to_binary;
  return {};
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path.string(), "cannot open shader");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string embedded_source(const std::string& name) {
  for (const EmbeddedShader& shader : kEmbeddedShaders)
    if (name == shader.name) return shader.source;
  throw Error("shaders/" + name, "no such shader module (not compiled in)");
}

Shader compile_stage(const GlFunctions& gl, GLenum stage,
                     std::initializer_list<const char*> modules, const std::string& defines) {
  // "#line 1 <n>" makes compiler messages read "<n>:<line>", n indexing `modules`.
  std::string source = "#version 450 core\n" + defines;
  int index = 0;
  for (const char* module : modules) {
    source += "#line 1 " + std::to_string(index++) + "\n";
    source += shader_module_source(module);
    source += "\n";
  }
  Shader shader(gl, gl.CreateShader(stage));
  const char* text = source.c_str();
  gl.ShaderSource(shader.id(), 1, &text, nullptr);
  gl.CompileShader(shader.id());
  GLint ok = GL_FALSE;
  gl.GetShaderiv(shader.id(), GL_COMPILE_STATUS, &ok);
  if (ok != GL_TRUE) {
    GLint length = 0;
    gl.GetShaderiv(shader.id(), GL_INFO_LOG_LENGTH, &length);
    std::string log(size_t(std::max(length, 1)), '\0');
    gl.GetShaderInfoLog(shader.id(), GLsizei(log.size()), nullptr, log.data());
    std::string names;
    index = 0;
    for (const char* module : modules) {
      if (index > 0) names += ", ";
      names += std::to_string(index++) + "=" + module;
    }
    throw Error("shaders/" + std::string(*(modules.end() - 1)),
                "compile error (source numbers: " + names + "):\n" + log.c_str());
  }
  return shader;
}

}  // namespace

std::string shader_module_source(const std::string& name) {
  fs::path dir = shader_dir();
  if (dir.empty()) return embedded_source(name);
  return read_text(dir / name);
}

std::string compiled_in_shader_source(const std::string& name) {
  return embedded_source(name);
}

std::string shader_source_location() {
  fs::path dir = shader_dir();
  return dir.empty() ? std::string("compiled-in") : dir.string();
}

Program build_program(const GlFunctions& gl, const ProgramStages& stages) {
  Shader vertex = compile_stage(gl, GL_VERTEX_SHADER, stages.vertex, stages.defines);
  Shader fragment = compile_stage(gl, GL_FRAGMENT_SHADER, stages.fragment, stages.defines);
  Program program(gl, gl.CreateProgram());
  gl.AttachShader(program.id(), vertex.id());
  gl.AttachShader(program.id(), fragment.id());
  gl.LinkProgram(program.id());
  GLint ok = GL_FALSE;
  gl.GetProgramiv(program.id(), GL_LINK_STATUS, &ok);
  if (ok != GL_TRUE) {
    GLint length = 0;
    gl.GetProgramiv(program.id(), GL_INFO_LOG_LENGTH, &length);
    std::string log(size_t(std::max(length, 1)), '\0');
    gl.GetProgramInfoLog(program.id(), GLsizei(log.size()), nullptr, log.data());
    throw Error("shaders/" + std::string(*(stages.fragment.end() - 1)),
                std::string("link error:\n") + log.c_str());
  }
  return program;
}

}  // namespace occ::gl
