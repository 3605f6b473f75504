// The GL loader ImGui's OpenGL3 backend is compiled against (force-included into its source; see
// studio/CMakeLists.txt). The backend calls gl* names directly, so they are macros over one table
// of entry points filled from our GlContext; the table is process-wide because the backend's
// calls are, and OSMesa and EGL give the same addresses for every context.
#pragma once

#include <GL/glcorearb.h>

namespace occ::gl {
class GlContext;
}

// X(type, name): every entry point imgui_impl_opengl3.cpp (1.86) calls, plus the few the
// studio's own texture uploads and read-back use.
#define OCC_IMGUI_GL_FUNCTIONS(X)                              \
  X(PFNGLACTIVETEXTUREPROC, ActiveTexture)                     \
  X(PFNGLATTACHSHADERPROC, AttachShader)                       \
  X(PFNGLBINDBUFFERPROC, BindBuffer)                           \
  X(PFNGLBINDSAMPLERPROC, BindSampler)                         \
  X(PFNGLBINDTEXTUREPROC, BindTexture)                         \
  X(PFNGLBINDVERTEXARRAYPROC, BindVertexArray)                 \
  X(PFNGLBLENDEQUATIONPROC, BlendEquation)                     \
  X(PFNGLBLENDEQUATIONSEPARATEPROC, BlendEquationSeparate)     \
  X(PFNGLBLENDFUNCSEPARATEPROC, BlendFuncSeparate)             \
  X(PFNGLBUFFERDATAPROC, BufferData)                           \
  X(PFNGLBUFFERSUBDATAPROC, BufferSubData)                     \
  X(PFNGLCLIPCONTROLPROC, ClipControl)                         \
  X(PFNGLCOMPILESHADERPROC, CompileShader)                     \
  X(PFNGLCREATEPROGRAMPROC, CreateProgram)                     \
  X(PFNGLCREATESHADERPROC, CreateShader)                       \
  X(PFNGLDELETEBUFFERSPROC, DeleteBuffers)                     \
  X(PFNGLDELETEPROGRAMPROC, DeleteProgram)                     \
  X(PFNGLDELETESHADERPROC, DeleteShader)                       \
  X(PFNGLDELETETEXTURESPROC, DeleteTextures)                   \
  X(PFNGLDELETEVERTEXARRAYSPROC, DeleteVertexArrays)           \
  X(PFNGLDETACHSHADERPROC, DetachShader)                       \
  X(PFNGLDISABLEPROC, Disable)                                 \
  X(PFNGLDRAWELEMENTSPROC, DrawElements)                       \
  X(PFNGLDRAWELEMENTSBASEVERTEXPROC, DrawElementsBaseVertex)   \
  X(PFNGLENABLEPROC, Enable)                                   \
  X(PFNGLENABLEVERTEXATTRIBARRAYPROC, EnableVertexAttribArray) \
  X(PFNGLGENBUFFERSPROC, GenBuffers)                           \
  X(PFNGLGENTEXTURESPROC, GenTextures)                         \
  X(PFNGLGENVERTEXARRAYSPROC, GenVertexArrays)                 \
  X(PFNGLGETATTRIBLOCATIONPROC, GetAttribLocation)             \
  X(PFNGLGETINTEGERVPROC, GetIntegerv)                         \
  X(PFNGLGETPROGRAMINFOLOGPROC, GetProgramInfoLog)             \
  X(PFNGLGETPROGRAMIVPROC, GetProgramiv)                       \
  X(PFNGLGETSHADERINFOLOGPROC, GetShaderInfoLog)               \
  X(PFNGLGETSHADERIVPROC, GetShaderiv)                         \
  X(PFNGLGETSTRINGPROC, GetString)                             \
  X(PFNGLGETSTRINGIPROC, GetStringi)                           \
  X(PFNGLGETUNIFORMLOCATIONPROC, GetUniformLocation)           \
  X(PFNGLISENABLEDPROC, IsEnabled)                             \
  X(PFNGLLINKPROGRAMPROC, LinkProgram)                         \
  X(PFNGLPIXELSTOREIPROC, PixelStorei)                         \
  X(PFNGLPOLYGONMODEPROC, PolygonMode)                         \
  X(PFNGLSCISSORPROC, Scissor)                                 \
  X(PFNGLSHADERSOURCEPROC, ShaderSource)                       \
  X(PFNGLTEXIMAGE2DPROC, TexImage2D)                           \
  X(PFNGLTEXSUBIMAGE2DPROC, TexSubImage2D)                     \
  X(PFNGLTEXPARAMETERIPROC, TexParameteri)                     \
  X(PFNGLUNIFORM1IPROC, Uniform1i)                             \
  X(PFNGLUNIFORMMATRIX4FVPROC, UniformMatrix4fv)               \
  X(PFNGLUSEPROGRAMPROC, UseProgram)                           \
  X(PFNGLVERTEXATTRIBPOINTERPROC, VertexAttribPointer)         \
  X(PFNGLVIEWPORTPROC, Viewport)                               \
  /* the studio's frame target and read-back */                \
  X(PFNGLGENFRAMEBUFFERSPROC, GenFramebuffers)                 \
  X(PFNGLDELETEFRAMEBUFFERSPROC, DeleteFramebuffers)           \
  X(PFNGLBINDFRAMEBUFFERPROC, BindFramebuffer)                 \
  X(PFNGLFRAMEBUFFERTEXTURE2DPROC, FramebufferTexture2D)       \
  X(PFNGLCHECKFRAMEBUFFERSTATUSPROC, CheckFramebufferStatus)   \
  X(PFNGLCLEARCOLORPROC, ClearColor)                           \
  X(PFNGLCLEARPROC, Clear)                                     \
  X(PFNGLREADPIXELSPROC, ReadPixels)                           \
  X(PFNGLFINISHPROC, Finish)                                   \
  X(PFNGLBLITFRAMEBUFFERPROC, BlitFramebuffer)                 \
  X(PFNGLREADBUFFERPROC, ReadBuffer)                           \
  X(PFNGLGETERRORPROC, GetError)

namespace occ::studio {

struct ImGuiGlTable {
#define OCC_IMGUI_GL_DECLARE(type, name) type name = nullptr;
  OCC_IMGUI_GL_FUNCTIONS(OCC_IMGUI_GL_DECLARE)
#undef OCC_IMGUI_GL_DECLARE
};

// The table the gl* macros below read. Filled by load_imgui_gl().
extern ImGuiGlTable imgui_gl;

// Loads every entry point from `context` (current on the calling thread); throws occ::Error
// naming the first one missing. Loading again (a second context) is harmless.
void load_imgui_gl(const occ::gl::GlContext& context);

}  // namespace occ::studio

#define glActiveTexture occ::studio::imgui_gl.ActiveTexture
#define glAttachShader occ::studio::imgui_gl.AttachShader
#define glBindBuffer occ::studio::imgui_gl.BindBuffer
#define glBindSampler occ::studio::imgui_gl.BindSampler
#define glBindTexture occ::studio::imgui_gl.BindTexture
#define glBindVertexArray occ::studio::imgui_gl.BindVertexArray
#define glBlendEquation occ::studio::imgui_gl.BlendEquation
#define glBlendEquationSeparate occ::studio::imgui_gl.BlendEquationSeparate
#define glBlendFuncSeparate occ::studio::imgui_gl.BlendFuncSeparate
#define glBufferData occ::studio::imgui_gl.BufferData
#define glBufferSubData occ::studio::imgui_gl.BufferSubData
#define glClipControl occ::studio::imgui_gl.ClipControl
#define glCompileShader occ::studio::imgui_gl.CompileShader
#define glCreateProgram occ::studio::imgui_gl.CreateProgram
#define glCreateShader occ::studio::imgui_gl.CreateShader
#define glDeleteBuffers occ::studio::imgui_gl.DeleteBuffers
#define glDeleteProgram occ::studio::imgui_gl.DeleteProgram
#define glDeleteShader occ::studio::imgui_gl.DeleteShader
#define glDeleteTextures occ::studio::imgui_gl.DeleteTextures
#define glDeleteVertexArrays occ::studio::imgui_gl.DeleteVertexArrays
#define glDetachShader occ::studio::imgui_gl.DetachShader
#define glDisable occ::studio::imgui_gl.Disable
#define glDrawElements occ::studio::imgui_gl.DrawElements
#define glDrawElementsBaseVertex occ::studio::imgui_gl.DrawElementsBaseVertex
#define glEnable occ::studio::imgui_gl.Enable
#define glEnableVertexAttribArray occ::studio::imgui_gl.EnableVertexAttribArray
#define glGenBuffers occ::studio::imgui_gl.GenBuffers
#define glGenTextures occ::studio::imgui_gl.GenTextures
#define glGenVertexArrays occ::studio::imgui_gl.GenVertexArrays
#define glGetAttribLocation occ::studio::imgui_gl.GetAttribLocation
#define glGetIntegerv occ::studio::imgui_gl.GetIntegerv
#define glGetProgramInfoLog occ::studio::imgui_gl.GetProgramInfoLog
#define glGetProgramiv occ::studio::imgui_gl.GetProgramiv
#define glGetShaderInfoLog occ::studio::imgui_gl.GetShaderInfoLog
#define glGetShaderiv occ::studio::imgui_gl.GetShaderiv
#define glGetString occ::studio::imgui_gl.GetString
#define glGetStringi occ::studio::imgui_gl.GetStringi
#define glGetUniformLocation occ::studio::imgui_gl.GetUniformLocation
#define glIsEnabled occ::studio::imgui_gl.IsEnabled
#define glLinkProgram occ::studio::imgui_gl.LinkProgram
#define glPixelStorei occ::studio::imgui_gl.PixelStorei
#define glPolygonMode occ::studio::imgui_gl.PolygonMode
#define glScissor occ::studio::imgui_gl.Scissor
#define glShaderSource occ::studio::imgui_gl.ShaderSource
#define glTexImage2D occ::studio::imgui_gl.TexImage2D
#define glTexSubImage2D occ::studio::imgui_gl.TexSubImage2D
#define glTexParameteri occ::studio::imgui_gl.TexParameteri
#define glUniform1i occ::studio::imgui_gl.Uniform1i
#define glUniformMatrix4fv occ::studio::imgui_gl.UniformMatrix4fv
#define glUseProgram occ::studio::imgui_gl.UseProgram
#define glVertexAttribPointer occ::studio::imgui_gl.VertexAttribPointer
#define glViewport occ::studio::imgui_gl.Viewport
#define glGenFramebuffers occ::studio::imgui_gl.GenFramebuffers
#define glDeleteFramebuffers occ::studio::imgui_gl.DeleteFramebuffers
#define glBindFramebuffer occ::studio::imgui_gl.BindFramebuffer
#define glFramebufferTexture2D occ::studio::imgui_gl.FramebufferTexture2D
#define glCheckFramebufferStatus occ::studio::imgui_gl.CheckFramebufferStatus
#define glClearColor occ::studio::imgui_gl.ClearColor
#define glClear occ::studio::imgui_gl.Clear
#define glReadPixels occ::studio::imgui_gl.ReadPixels
#define glFinish occ::studio::imgui_gl.Finish
#define glBlitFramebuffer occ::studio::imgui_gl.BlitFramebuffer
#define glReadBuffer occ::studio::imgui_gl.ReadBuffer
#define glGetError occ::studio::imgui_gl.GetError
