#pragma once
// The GL and OSMesa functions the renderer calls, as pointers loaded from libOSMesa the first
// time a Renderer is made (LoadGl): a program that never renders never maps Mesa and its LLVM
// (about 50 MiB and 50 ms at start-up). Declared in namespace simip::sim with the functions'
// own names, so the renderer's unqualified calls find these pointers; a call to a GL function
// missing from the list does not link (the program is not linked to libOSMesa).

#define GL_GLEXT_PROTOTYPES 1
#include <GL/gl.h>
#include <GL/glext.h>
#include <GL/osmesa.h>

namespace simip::sim {

#define SIMIP_GL_FUNCTIONS(X)   \
  X(glActiveTexture)            \
  X(glAttachShader)             \
  X(glBindBuffer)               \
  X(glBindFramebuffer)          \
  X(glBindImageTexture)         \
  X(glBindRenderbuffer)         \
  X(glBindTexture)              \
  X(glBindVertexArray)          \
  X(glBufferData)               \
  X(glCheckFramebufferStatus)   \
  X(glClear)                    \
  X(glClearBufferfv)            \
  X(glClearBufferuiv)           \
  X(glClearDepth)               \
  X(glClearTexImage)            \
  X(glColorMaski)               \
  X(glCompileShader)            \
  X(glCreateProgram)            \
  X(glCreateShader)             \
  X(glCullFace)                 \
  X(glDeleteFramebuffers)       \
  X(glDeleteRenderbuffers)      \
  X(glDeleteShader)             \
  X(glDeleteTextures)           \
  X(glDepthFunc)                \
  X(glDepthMask)                \
  X(glDisable)                  \
  X(glDrawArrays)               \
  X(glDrawBuffer)               \
  X(glDrawBuffers)              \
  X(glDrawElements)             \
  X(glEnable)                   \
  X(glEnableVertexAttribArray)  \
  X(glFramebufferRenderbuffer)  \
  X(glFramebufferTexture2D)     \
  X(glFrontFace)                \
  X(glGenBuffers)               \
  X(glGenFramebuffers)          \
  X(glGenRenderbuffers)         \
  X(glGenTextures)              \
  X(glGenVertexArrays)          \
  X(glGenerateMipmap)           \
  X(glGetError)                 \
  X(glGetProgramInfoLog)        \
  X(glGetProgramiv)             \
  X(glGetShaderInfoLog)         \
  X(glGetShaderiv)              \
  X(glGetString)                \
  X(glGetTexImage)              \
  X(glGetUniformLocation)       \
  X(glLinkProgram)              \
  X(glMemoryBarrier)            \
  X(glPixelStorei)              \
  X(glPolygonOffset)            \
  X(glReadBuffer)               \
  X(glReadPixels)               \
  X(glRenderbufferStorage)      \
  X(glShaderSource)             \
  X(glTexImage2D)               \
  X(glTexParameterfv)           \
  X(glTexParameteri)            \
  X(glTexStorage2D)             \
  X(glUniform1f)                \
  X(glUniform1i)                \
  X(glUniform1ui)               \
  X(glUniform3fv)               \
  X(glUniformMatrix3fv)         \
  X(glUniformMatrix4fv)         \
  X(glUseProgram)               \
  X(glVertexAttribIPointer)     \
  X(glVertexAttribPointer)      \
  X(glViewport)                 \
  X(OSMesaCreateContextAttribs) \
  X(OSMesaDestroyContext)       \
  X(OSMesaMakeCurrent)

#define SIMIP_GL_POINTER(name) inline decltype(&::name) name = nullptr;
SIMIP_GL_FUNCTIONS(SIMIP_GL_POINTER)
#undef SIMIP_GL_POINTER

/// Loads libOSMesa and every function above, once per process (thread-safe). Throws
/// std::runtime_error naming what is missing.
void LoadGl();

}  // namespace simip::sim
