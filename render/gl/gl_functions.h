// The GL 4.5 entry points the renderer uses, loaded through GlContext::proc_address. A small
// table instead of GLEW/glad: only what we call, checked once at start-up.
// Private to render/gl (it exposes GL types).
#pragma once

#include <GL/glcorearb.h>

namespace occ::gl {

class GlContext;

// X(type, name): member `name` holds gl<name>.
#define OCC_GL_FUNCTIONS(X)                                            \
  X(PFNGLGETERRORPROC, GetError)                                       \
  X(PFNGLGETSTRINGPROC, GetString)                                     \
  X(PFNGLGETINTEGERVPROC, GetIntegerv)                                 \
  X(PFNGLENABLEPROC, Enable)                                           \
  X(PFNGLDISABLEPROC, Disable)                                         \
  X(PFNGLVIEWPORTPROC, Viewport)                                       \
  X(PFNGLSCISSORPROC, Scissor)                                         \
  X(PFNGLCLEARPROC, Clear)                                             \
  X(PFNGLCLEARBUFFERFVPROC, ClearBufferfv)                             \
  X(PFNGLCLEARBUFFERUIVPROC, ClearBufferuiv)                           \
  X(PFNGLDEPTHFUNCPROC, DepthFunc)                                     \
  X(PFNGLDEPTHMASKPROC, DepthMask)                                     \
  X(PFNGLDEPTHRANGEPROC, DepthRange)                                   \
  X(PFNGLCOLORMASKPROC, ColorMask)                                     \
  X(PFNGLCULLFACEPROC, CullFace)                                       \
  X(PFNGLFRONTFACEPROC, FrontFace)                                     \
  X(PFNGLPOLYGONOFFSETPROC, PolygonOffset)                             \
  X(PFNGLBLENDFUNCPROC, BlendFunc)                                     \
  X(PFNGLCLIPCONTROLPROC, ClipControl)                                 \
  X(PFNGLPIXELSTOREIPROC, PixelStorei)                                 \
  X(PFNGLREADPIXELSPROC, ReadPixels)                                   \
  X(PFNGLREADBUFFERPROC, ReadBuffer)                                   \
  X(PFNGLDRAWBUFFERSPROC, DrawBuffers)                                 \
  X(PFNGLFINISHPROC, Finish)                                           \
  /* buffers and vertex arrays (direct state access) */                \
  X(PFNGLCREATEBUFFERSPROC, CreateBuffers)                             \
  X(PFNGLDELETEBUFFERSPROC, DeleteBuffers)                             \
  X(PFNGLNAMEDBUFFERDATAPROC, NamedBufferData)                         \
  X(PFNGLCREATEVERTEXARRAYSPROC, CreateVertexArrays)                   \
  X(PFNGLDELETEVERTEXARRAYSPROC, DeleteVertexArrays)                   \
  X(PFNGLBINDVERTEXARRAYPROC, BindVertexArray)                         \
  X(PFNGLVERTEXARRAYVERTEXBUFFERPROC, VertexArrayVertexBuffer)         \
  X(PFNGLVERTEXARRAYELEMENTBUFFERPROC, VertexArrayElementBuffer)       \
  X(PFNGLENABLEVERTEXARRAYATTRIBPROC, EnableVertexArrayAttrib)         \
  X(PFNGLVERTEXARRAYATTRIBFORMATPROC, VertexArrayAttribFormat)         \
  X(PFNGLVERTEXARRAYATTRIBIFORMATPROC, VertexArrayAttribIFormat)       \
  X(PFNGLVERTEXARRAYATTRIBBINDINGPROC, VertexArrayAttribBinding)       \
  X(PFNGLDRAWELEMENTSPROC, DrawElements)                               \
  X(PFNGLDRAWARRAYSPROC, DrawArrays)                                   \
  /* textures and framebuffers */                                      \
  X(PFNGLCREATETEXTURESPROC, CreateTextures)                           \
  X(PFNGLDELETETEXTURESPROC, DeleteTextures)                           \
  X(PFNGLTEXTURESTORAGE2DPROC, TextureStorage2D)                       \
  X(PFNGLTEXTURESTORAGE2DMULTISAMPLEPROC, TextureStorage2DMultisample) \
  X(PFNGLTEXTUREPARAMETERIPROC, TextureParameteri)                     \
  X(PFNGLTEXTUREPARAMETERFVPROC, TextureParameterfv)                   \
  X(PFNGLBINDTEXTUREUNITPROC, BindTextureUnit)                         \
  X(PFNGLCREATEFRAMEBUFFERSPROC, CreateFramebuffers)                   \
  X(PFNGLDELETEFRAMEBUFFERSPROC, DeleteFramebuffers)                   \
  X(PFNGLNAMEDFRAMEBUFFERTEXTUREPROC, NamedFramebufferTexture)         \
  X(PFNGLNAMEDFRAMEBUFFERDRAWBUFFERSPROC, NamedFramebufferDrawBuffers) \
  X(PFNGLNAMEDFRAMEBUFFERDRAWBUFFERPROC, NamedFramebufferDrawBuffer)   \
  X(PFNGLNAMEDFRAMEBUFFERREADBUFFERPROC, NamedFramebufferReadBuffer)   \
  X(PFNGLCHECKNAMEDFRAMEBUFFERSTATUSPROC, CheckNamedFramebufferStatus) \
  X(PFNGLBINDFRAMEBUFFERPROC, BindFramebuffer)                         \
  X(PFNGLBLITNAMEDFRAMEBUFFERPROC, BlitNamedFramebuffer)               \
  /* shaders */                                                        \
  X(PFNGLCREATESHADERPROC, CreateShader)                               \
  X(PFNGLDELETESHADERPROC, DeleteShader)                               \
  X(PFNGLSHADERSOURCEPROC, ShaderSource)                               \
  X(PFNGLCOMPILESHADERPROC, CompileShader)                             \
  X(PFNGLGETSHADERIVPROC, GetShaderiv)                                 \
  X(PFNGLGETSHADERINFOLOGPROC, GetShaderInfoLog)                       \
  X(PFNGLCREATEPROGRAMPROC, CreateProgram)                             \
  X(PFNGLDELETEPROGRAMPROC, DeleteProgram)                             \
  X(PFNGLATTACHSHADERPROC, AttachShader)                               \
  X(PFNGLLINKPROGRAMPROC, LinkProgram)                                 \
  X(PFNGLGETPROGRAMIVPROC, GetProgramiv)                               \
  X(PFNGLGETPROGRAMINFOLOGPROC, GetProgramInfoLog)                     \
  X(PFNGLUSEPROGRAMPROC, UseProgram)                                   \
  X(PFNGLGETUNIFORMLOCATIONPROC, GetUniformLocation)                   \
  X(PFNGLPROGRAMUNIFORM1IPROC, ProgramUniform1i)                       \
  X(PFNGLPROGRAMUNIFORM1IVPROC, ProgramUniform1iv)                     \
  X(PFNGLPROGRAMUNIFORM1FPROC, ProgramUniform1f)                       \
  X(PFNGLPROGRAMUNIFORM2FPROC, ProgramUniform2f)                       \
  X(PFNGLPROGRAMUNIFORM2FVPROC, ProgramUniform2fv)                     \
  X(PFNGLPROGRAMUNIFORM3FPROC, ProgramUniform3f)                       \
  X(PFNGLPROGRAMUNIFORM4FPROC, ProgramUniform4f)                       \
  X(PFNGLPROGRAMUNIFORM3FVPROC, ProgramUniform3fv)                     \
  X(PFNGLPROGRAMUNIFORM4FVPROC, ProgramUniform4fv)                     \
  X(PFNGLPROGRAMUNIFORMMATRIX4FVPROC, ProgramUniformMatrix4fv)

struct GlFunctions {
#define OCC_GL_DECLARE(type, name) type name = nullptr;
  OCC_GL_FUNCTIONS(OCC_GL_DECLARE)
#undef OCC_GL_DECLARE

  // Loads every entry point from the current context; throws occ::Error naming the first one
  // the implementation lacks.
  explicit GlFunctions(const GlContext& context);

  // Throws occ::Error("GL", "<step>: <error name>") if a GL error is pending.
  void check(const char* step) const;
};

}  // namespace occ::gl
