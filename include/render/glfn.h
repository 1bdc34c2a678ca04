/* glfn: the GL entry points the renderer calls, as a table of function
 * pointers filled through the context back end's GetProcAddress (OSMesa's
 * or EGL's), so that no GL library is linked at build time and a process
 * that draws nothing never loads one (libOSMesa and Mesa's EGL pull in
 * libLLVM: tens of ms of relocation at start-up).
 *
 * Only render/gl.c and render/draw.c include this header. It includes
 * <GL/gl.h> for the types and then renames every gl* call used in the
 * renderer to a call through the calling thread's current table, which
 * bk_gl_make_current() sets. A table per context, not per process, because
 * two back ends (OSMesa and EGL) may hand out different dispatch stubs. */
#ifndef BK_RENDER_GLFN_H
#define BK_RENDER_GLFN_H

#include <GL/gl.h>
#include <GL/glext.h>
#include <stddef.h>

/* X(return type, name without the gl prefix, parameter list) */
#define BK_GLFN_LIST(X) \
    X(void, ActiveTexture, (GLenum texture)) \
    X(void, AttachShader, (GLuint program, GLuint shader)) \
    X(void, BindBuffer, (GLenum target, GLuint buffer)) \
    X(void, BindFramebuffer, (GLenum target, GLuint framebuffer)) \
    X(void, BindRenderbuffer, (GLenum target, GLuint renderbuffer)) \
    X(void, BindTexture, (GLenum target, GLuint texture)) \
    X(void, BindVertexArray, (GLuint array)) \
    X(void, BlendFuncSeparate, (GLenum sfactorRGB, GLenum dfactorRGB, GLenum sfactorAlpha, GLenum dfactorAlpha)) \
    X(void, BlitFramebuffer, (GLint srcX0, GLint srcY0, GLint srcX1, GLint srcY1, GLint dstX0, GLint dstY0, GLint dstX1, GLint dstY1, GLbitfield mask, GLenum filter)) \
    X(void, BufferData, (GLenum target, GLsizeiptr size, const void *data, GLenum usage)) \
    X(void, BufferSubData, (GLenum target, GLintptr offset, GLsizeiptr size, const void *data)) \
    X(GLenum, CheckFramebufferStatus, (GLenum target)) \
    X(void, Clear, (GLbitfield mask)) \
    X(void, ClearColor, (GLfloat red, GLfloat green, GLfloat blue, GLfloat alpha)) \
    X(void, ClearDepth, (GLdouble depth)) \
    X(void, ClearStencil, (GLint s)) \
    X(GLenum, ClientWaitSync, (GLsync sync, GLbitfield flags, GLuint64 timeout)) \
    X(void, ColorMask, (GLboolean red, GLboolean green, GLboolean blue, GLboolean alpha)) \
    X(void, CompileShader, (GLuint shader)) \
    X(GLuint, CreateProgram, (void)) \
    X(GLuint, CreateShader, (GLenum type)) \
    X(void, DeleteBuffers, (GLsizei n, const GLuint *buffers)) \
    X(void, DeleteFramebuffers, (GLsizei n, const GLuint *framebuffers)) \
    X(void, DeleteProgram, (GLuint program)) \
    X(void, DeleteRenderbuffers, (GLsizei n, const GLuint *renderbuffers)) \
    X(void, DeleteShader, (GLuint shader)) \
    X(void, DeleteSync, (GLsync sync)) \
    X(void, DeleteTextures, (GLsizei n, const GLuint *textures)) \
    X(void, DeleteVertexArrays, (GLsizei n, const GLuint *arrays)) \
    X(void, DepthFunc, (GLenum func)) \
    X(void, DepthMask, (GLboolean flag)) \
    X(void, Disable, (GLenum cap)) \
    X(void, DrawArrays, (GLenum mode, GLint first, GLsizei count)) \
    X(void, Enable, (GLenum cap)) \
    X(void, EnableVertexAttribArray, (GLuint index)) \
    X(GLsync, FenceSync, (GLenum condition, GLbitfield flags)) \
    X(void, Flush, (void)) \
    X(void, FramebufferRenderbuffer, (GLenum target, GLenum attachment, GLenum renderbuffertarget, GLuint renderbuffer)) \
    X(void, GenBuffers, (GLsizei n, GLuint *buffers)) \
    X(void, GenFramebuffers, (GLsizei n, GLuint *framebuffers)) \
    X(void, GenRenderbuffers, (GLsizei n, GLuint *renderbuffers)) \
    X(void, GenTextures, (GLsizei n, GLuint *textures)) \
    X(void, GenVertexArrays, (GLsizei n, GLuint *arrays)) \
    X(GLenum, GetError, (void)) \
    X(void, GetIntegerv, (GLenum pname, GLint *data)) \
    X(void, GetProgramInfoLog, (GLuint program, GLsizei bufSize, GLsizei *length, GLchar *infoLog)) \
    X(void, GetProgramiv, (GLuint program, GLenum pname, GLint *params)) \
    X(void, GetShaderInfoLog, (GLuint shader, GLsizei bufSize, GLsizei *length, GLchar *infoLog)) \
    X(void, GetShaderiv, (GLuint shader, GLenum pname, GLint *params)) \
    X(const GLubyte *, GetString, (GLenum name)) \
    X(GLint, GetUniformLocation, (GLuint program, const GLchar *name)) \
    X(void, LinkProgram, (GLuint program)) \
    X(void *, MapBufferRange, (GLenum target, GLintptr offset, GLsizeiptr length, GLbitfield access)) \
    X(void, PixelStorei, (GLenum pname, GLint param)) \
    X(void, ReadPixels, (GLint x, GLint y, GLsizei width, GLsizei height, GLenum format, GLenum type, void *pixels)) \
    X(void, RenderbufferStorage, (GLenum target, GLenum internalformat, GLsizei width, GLsizei height)) \
    X(void, RenderbufferStorageMultisample, (GLenum target, GLsizei samples, GLenum internalformat, GLsizei width, GLsizei height)) \
    X(void, Scissor, (GLint x, GLint y, GLsizei width, GLsizei height)) \
    X(void, ShaderSource, (GLuint shader, GLsizei count, const GLchar *const *string, const GLint *length)) \
    X(void, StencilFunc, (GLenum func, GLint ref, GLuint mask)) \
    X(void, StencilOp, (GLenum fail, GLenum zfail, GLenum zpass)) \
    X(void, TexBuffer, (GLenum target, GLenum internalformat, GLuint buffer)) \
    X(void, TexImage2D, (GLenum target, GLint level, GLint internalformat, GLsizei width, GLsizei height, GLint border, GLenum format, GLenum type, const void *pixels)) \
    X(void, TexParameteri, (GLenum target, GLenum pname, GLint param)) \
    X(void, Uniform1i, (GLint location, GLint v0)) \
    X(void, Uniform2f, (GLint location, GLfloat v0, GLfloat v1)) \
    X(void, Uniform4f, (GLint location, GLfloat v0, GLfloat v1, GLfloat v2, GLfloat v3)) \
    X(GLboolean, UnmapBuffer, (GLenum target)) \
    X(void, UseProgram, (GLuint program)) \
    X(void, VertexAttribIPointer, (GLuint index, GLint size, GLenum type, GLsizei stride, const void *pointer)) \
    X(void, VertexAttribPointer, (GLuint index, GLint size, GLenum type, GLboolean normalized, GLsizei stride, const void *pointer)) \
    X(void, Viewport, (GLint x, GLint y, GLsizei width, GLsizei height))

#define BK_GLFN_FIELD(ret, name, params) ret (*name) params;
typedef struct bk_glfn {
    BK_GLFN_LIST(BK_GLFN_FIELD)
} bk_glfn;
#undef BK_GLFN_FIELD

/* A GL function as the back ends return it (cast to its real type). */
typedef void (*bk_gl_proc)(void);

/* Fills t by looking up "gl" + name for every entry with get(ctx, name).
 * Returns 0, or -1 naming the first entry point the back end lacks in
 * missing (>= 64 bytes). */
int bk_glfn_load(bk_glfn *t, bk_gl_proc (*get)(void *ctx, const char *name), void *ctx,
                 char *missing, size_t missing_len);

/* The table of the context current on this thread (NULL: none yet). */
extern _Thread_local const bk_glfn *bk_glfn_current;

#define glActiveTexture bk_glfn_current->ActiveTexture
#define glAttachShader bk_glfn_current->AttachShader
#define glBindBuffer bk_glfn_current->BindBuffer
#define glBindFramebuffer bk_glfn_current->BindFramebuffer
#define glBindRenderbuffer bk_glfn_current->BindRenderbuffer
#define glBindTexture bk_glfn_current->BindTexture
#define glBindVertexArray bk_glfn_current->BindVertexArray
#define glBlendFuncSeparate bk_glfn_current->BlendFuncSeparate
#define glBlitFramebuffer bk_glfn_current->BlitFramebuffer
#define glBufferData bk_glfn_current->BufferData
#define glBufferSubData bk_glfn_current->BufferSubData
#define glCheckFramebufferStatus bk_glfn_current->CheckFramebufferStatus
#define glClear bk_glfn_current->Clear
#define glClearColor bk_glfn_current->ClearColor
#define glClearDepth bk_glfn_current->ClearDepth
#define glClearStencil bk_glfn_current->ClearStencil
#define glClientWaitSync bk_glfn_current->ClientWaitSync
#define glColorMask bk_glfn_current->ColorMask
#define glCompileShader bk_glfn_current->CompileShader
#define glCreateProgram bk_glfn_current->CreateProgram
#define glCreateShader bk_glfn_current->CreateShader
#define glDeleteBuffers bk_glfn_current->DeleteBuffers
#define glDeleteFramebuffers bk_glfn_current->DeleteFramebuffers
#define glDeleteProgram bk_glfn_current->DeleteProgram
#define glDeleteRenderbuffers bk_glfn_current->DeleteRenderbuffers
#define glDeleteShader bk_glfn_current->DeleteShader
#define glDeleteSync bk_glfn_current->DeleteSync
#define glDeleteTextures bk_glfn_current->DeleteTextures
#define glDeleteVertexArrays bk_glfn_current->DeleteVertexArrays
#define glDepthFunc bk_glfn_current->DepthFunc
#define glDepthMask bk_glfn_current->DepthMask
#define glDisable bk_glfn_current->Disable
#define glDrawArrays bk_glfn_current->DrawArrays
#define glEnable bk_glfn_current->Enable
#define glEnableVertexAttribArray bk_glfn_current->EnableVertexAttribArray
#define glFenceSync bk_glfn_current->FenceSync
#define glFlush bk_glfn_current->Flush
#define glFramebufferRenderbuffer bk_glfn_current->FramebufferRenderbuffer
#define glGenBuffers bk_glfn_current->GenBuffers
#define glGenFramebuffers bk_glfn_current->GenFramebuffers
#define glGenRenderbuffers bk_glfn_current->GenRenderbuffers
#define glGenTextures bk_glfn_current->GenTextures
#define glGenVertexArrays bk_glfn_current->GenVertexArrays
#define glGetError bk_glfn_current->GetError
#define glGetIntegerv bk_glfn_current->GetIntegerv
#define glGetProgramInfoLog bk_glfn_current->GetProgramInfoLog
#define glGetProgramiv bk_glfn_current->GetProgramiv
#define glGetShaderInfoLog bk_glfn_current->GetShaderInfoLog
#define glGetShaderiv bk_glfn_current->GetShaderiv
#define glGetString bk_glfn_current->GetString
#define glGetUniformLocation bk_glfn_current->GetUniformLocation
#define glLinkProgram bk_glfn_current->LinkProgram
#define glMapBufferRange bk_glfn_current->MapBufferRange
#define glPixelStorei bk_glfn_current->PixelStorei
#define glReadPixels bk_glfn_current->ReadPixels
#define glRenderbufferStorage bk_glfn_current->RenderbufferStorage
#define glRenderbufferStorageMultisample bk_glfn_current->RenderbufferStorageMultisample
#define glScissor bk_glfn_current->Scissor
#define glShaderSource bk_glfn_current->ShaderSource
#define glStencilFunc bk_glfn_current->StencilFunc
#define glStencilOp bk_glfn_current->StencilOp
#define glTexBuffer bk_glfn_current->TexBuffer
#define glTexImage2D bk_glfn_current->TexImage2D
#define glTexParameteri bk_glfn_current->TexParameteri
#define glUniform1i bk_glfn_current->Uniform1i
#define glUniform2f bk_glfn_current->Uniform2f
#define glUniform4f bk_glfn_current->Uniform4f
#define glUnmapBuffer bk_glfn_current->UnmapBuffer
#define glUseProgram bk_glfn_current->UseProgram
#define glVertexAttribIPointer bk_glfn_current->VertexAttribIPointer
#define glVertexAttribPointer bk_glfn_current->VertexAttribPointer
#define glViewport bk_glfn_current->Viewport

#endif
