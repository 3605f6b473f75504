// GLSL sources and programs. A shader module is a file in shaders/ (no #version line; the
// library prepends "#version 450 core" and joins modules, so lighting code is written once).
// Sources come from $OCC_SHADER_DIR, else <executable dir>/shaders/, else the copies compiled
// into the binary, in that order.
#pragma once

#include <initializer_list>
#include <string>

#include "render/gl/gl_objects.h"

namespace occ::gl {

// The text of one module, e.g. "lit_fs.glsl"; throws occ::Error when no source has it.
std::string shader_module_source(const std::string& name);
// The copy compiled into the binary (for tests that check it matches shaders/).
std::string compiled_in_shader_source(const std::string& name);
// Where modules are read from: a folder, or "compiled-in".
std::string shader_source_location();

// Compiles one stage from modules joined in order and links a program from the stages.
// Throws occ::Error("shaders/<module>", "<compiler log>") on a compile or link error.
struct ProgramStages {
  std::initializer_list<const char*> vertex;
  std::initializer_list<const char*> fragment;
  std::string defines = {};  // "#define NAME value" lines put after #version in both stages
};
Program build_program(const GlFunctions& gl, const ProgramStages& stages);

}  // namespace occ::gl
