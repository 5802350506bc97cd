#pragma once
// The renderer's GL state, shared by its two files: renderer.cc (the context, meshes, the flat
// look's pass and read-back) and renderer_look.cc (the dataset look, shadows, the geometry
// channels). Not part of the interface.

#include <Eigen/Core>
#include <array>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "sim/render/gl_api.h"
#include "sim/render/look.h"
#include "sim/render/mesh.h"
#include "sim/render/renderer.h"

namespace simip::sim {
namespace gl {

/// Compiles one shader stage; throws std::runtime_error with the compiler's log.
GLuint Compile(GLenum type, const char* src);
/// Compiles and links a program of a vertex and a fragment stage.
GLuint Link(const char* vs, const char* fs);

struct GpuRange {
  GLsizei first = 0, count = 0;
  GLuint texture = 0;  ///< 0: untextured
};

struct GpuMesh {
  GLuint vao = 0, vbo = 0, ebo = 0;
  GLsizei count = 0;
  size_t triangles = 0;
  bool closed = true;
  std::vector<GpuRange> ranges;
};

/// Uniform locations of one of the two shading programs.
struct ShadeProgram {
  GLuint id = 0;
  GLint M = -1, V = -1, P = -1, light = -1, cam = -1, ambient = -1, diffuse = -1, tint = -1,
        instance = -1, cls = -1, bit = -1, tex = -1;
  // The look's program only.
  GLint tex_is_color = -1, tex_mean = -1, tex_scale = -1, specular = -1, shininess = -1, soft = -1,
        shadow_map = -1, shadow_VP = -1;

  static ShadeProgram Make(GLuint id) {
    ShadeProgram p;
    p.id = id;
    p.M = glGetUniformLocation(id, "u_M");
    p.V = glGetUniformLocation(id, "u_V");
    p.P = glGetUniformLocation(id, "u_P");
    p.light = glGetUniformLocation(id, "u_light");
    p.cam = glGetUniformLocation(id, "u_cam");
    p.ambient = glGetUniformLocation(id, "u_ambient");
    p.diffuse = glGetUniformLocation(id, "u_diffuse");
    p.tint = glGetUniformLocation(id, "u_tint");
    p.instance = glGetUniformLocation(id, "u_instance");
    p.cls = glGetUniformLocation(id, "u_class");
    p.bit = glGetUniformLocation(id, "u_bit");
    p.tex = glGetUniformLocation(id, "u_tex");
    p.tex_is_color = glGetUniformLocation(id, "u_tex_is_color");
    p.tex_mean = glGetUniformLocation(id, "u_tex_mean");
    p.tex_scale = glGetUniformLocation(id, "u_tex_scale");
    p.specular = glGetUniformLocation(id, "u_specular");
    p.shininess = glGetUniformLocation(id, "u_shininess");
    p.soft = glGetUniformLocation(id, "u_soft");
    p.shadow_map = glGetUniformLocation(id, "u_shadow_map");
    p.shadow_VP = glGetUniformLocation(id, "u_shadow_VP");
    return p;
  }
};

/// A look texture on the GPU, with the mean of its linear texels (for modulation).
struct LookTexture {
  std::shared_ptr<const TextureImage> image;  ///< kept alive: the cache is by its address
  GLuint id = 0;
  Eigen::Vector3f mean = Eigen::Vector3f::Ones();
};

}  // namespace gl

using gl::GpuMesh;
using gl::GpuRange;
using gl::LookTexture;
using gl::ShadeProgram;

struct Renderer::Impl {
  const AssetCatalogue* catalogue = nullptr;
  OSMesaContext ctx = nullptr;
  unsigned char dummy[4 * 4 * 4] = {};
  GLuint shade = 0;
  ShadeProgram plain, textured;
  /// The look's programs by LookVariant (renderer_look.cc), linked on first use; the frame each
  /// last had its per-frame uniforms set in.
  std::array<ShadeProgram, 12> look_programs;
  std::array<uint64_t, 12> look_program_frame{};
  uint64_t look_frame = 0;
  /// This frame's camera and light, for the look programs (DrawLook).
  Eigen::Matrix4f look_V = Eigen::Matrix4f::Identity(), look_P = Eigen::Matrix4f::Identity();
  Eigen::Vector3f look_cam = Eigen::Vector3f::Zero(), look_light = Eigen::Vector3f::UnitZ();
  GLuint shadow_program = 0, background_program = 0, empty_vao = 0;
  GLint shadow_M = -1, shadow_VP = -1, background_ray = -1, background_tex = -1;
  GLuint shadow_fbo = 0, shadow_tex = 0;
  bool shadow_dirty = true;
  Eigen::Matrix4f shadow_VP_matrix = Eigen::Matrix4f::Identity();
  float shadow_extent_m = 1;
  std::map<const TextureImage*, GLuint> textures;
  std::map<const TextureImage*, LookTexture> look_textures;
  Look look;
  GLuint fbo = 0, tex[4] = {}, depth_rb = 0;
  int fbo_w = 0, fbo_h = 0;
  // The geometry channels' pass: its own targets (normals, NOCS), the same depth buffer.
  GLuint channels_program = 0, channels_fbo = 0, channels_tex[2] = {};
  int channels_w = 0, channels_h = 0;
  GLint ch_M = -1, ch_V = -1, ch_P = -1, ch_center = -1, ch_scale = -1, ch_object = -1;
  std::map<std::string, GpuMesh> meshes;
  GpuMesh table;
  std::vector<Drawable> drawables;
  Appearance appearance;

  void MakeCurrent() {
    if (!OSMesaMakeCurrent(ctx, dummy, GL_UNSIGNED_BYTE, 4, 4)) {
      throw std::runtime_error("OSMesaMakeCurrent failed");
    }
  }

  GpuMesh Upload(const Mesh& m) {
    GpuMesh g;
    glGenVertexArrays(1, &g.vao);
    glBindVertexArray(g.vao);
    glGenBuffers(1, &g.vbo);
    glBindBuffer(GL_ARRAY_BUFFER, g.vbo);
    glBufferData(GL_ARRAY_BUFFER, m.vertices.size() * sizeof(MeshVertex), m.vertices.data(),
                 GL_STATIC_DRAW);
    glGenBuffers(1, &g.ebo);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.ebo);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, m.indices.size() * sizeof(uint32_t), m.indices.data(),
                 GL_STATIC_DRAW);
    const GLsizei stride = sizeof(MeshVertex);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, stride,
                          reinterpret_cast<void*>(offsetof(MeshVertex, p)));
    glEnableVertexAttribArray(1);
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, stride,
                          reinterpret_cast<void*>(offsetof(MeshVertex, n)));
    glEnableVertexAttribArray(2);
    glVertexAttribPointer(2, 3, GL_FLOAT, GL_FALSE, stride,
                          reinterpret_cast<void*>(offsetof(MeshVertex, c)));
    glEnableVertexAttribArray(3);
    glVertexAttribIPointer(3, 1, GL_UNSIGNED_INT, stride,
                           reinterpret_cast<void*>(offsetof(MeshVertex, label)));
    glEnableVertexAttribArray(4);
    glVertexAttribPointer(4, 2, GL_FLOAT, GL_FALSE, stride,
                          reinterpret_cast<void*>(offsetof(MeshVertex, uv)));
    glBindVertexArray(0);
    g.count = static_cast<GLsizei>(m.indices.size());
    g.triangles = m.triangles();
    g.closed = m.closed;
    for (const MeshRange& r : m.ranges) {
      g.ranges.push_back({static_cast<GLsizei>(r.first), static_cast<GLsizei>(r.count),
                          r.texture ? TextureFor(*r.texture) : 0});
    }
    if (g.ranges.empty()) g.ranges.push_back({0, g.count, 0});
    return g;
  }

  GLuint TextureFor(const TextureImage& t) {
    auto it = textures.find(&t);
    if (it != textures.end()) return it->second;
    GLuint id = 0;
    glGenTextures(1, &id);
    glBindTexture(GL_TEXTURE_2D, id);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB8, t.width, t.height, 0, GL_RGB, GL_UNSIGNED_BYTE,
                 t.rgb.data());
    glGenerateMipmap(GL_TEXTURE_2D);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_REPEAT);
    glBindTexture(GL_TEXTURE_2D, 0);
    textures.emplace(&t, id);
    return id;
  }

  const GpuMesh& MeshFor(const std::string& asset) {
    auto it = meshes.find(asset);
    if (it != meshes.end()) return it->second;
    return meshes.emplace(asset, Upload(BuildAssetMesh(catalogue->Get(asset)))).first->second;
  }

  /// The look's programs, made on first use (the flat look never compiles them).
  void EnsureLookPrograms();

  /// Draws the scene in the look (instead of the flat programs): the background beyond the
  /// table, the table, the drawables; labels, depth and amodal bits as the flat path writes them.
  void DrawLook(const Camera& camera, const Eigen::Matrix4f& V, const Eigen::Matrix4f& P,
                const Eigen::Vector3f& cam, const Eigen::Vector3f& light, bool table_fills_view,
                int amodal_count);

  const LookTexture& LookTextureFor(const std::shared_ptr<const TextureImage>& t);

  /// Depth from the key light of every drawable (the table only receives), once per scene.
  void RenderShadowMap();

  /// Makes the look program for a surface current, with this frame's uniforms and the
  /// material's: its own texture (`own`, 0 if none) wins over the material's.
  const ShadeProgram& UseLookProgram(const Material& mat, GLuint own);

  /// Draws the normals and NOCS of the scene as `camera` sees it into `view` (after the main
  /// pass, with the main FBO's size).
  void RenderChannels(const Eigen::Matrix4f& V, const Eigen::Matrix4f& P, View& view,
                      bool want_normals, bool want_nocs);

  void EnsureFbo(int w, int h) {
    if (fbo && w == fbo_w && h == fbo_h) return;
    if (fbo) {
      glDeleteFramebuffers(1, &fbo);
      glDeleteTextures(4, tex);
      glDeleteRenderbuffers(1, &depth_rb);
    }
    glGenFramebuffers(1, &fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glGenTextures(4, tex);
    // Attachments 0–2 are render targets; tex[3] is the amodal bit image (image unit 0).
    const GLenum formats[4] = {GL_RGBA8, GL_R32UI, GL_R32F, GL_R32UI};
    for (int i = 0; i < 4; ++i) {
      glBindTexture(GL_TEXTURE_2D, tex[i]);
      glTexStorage2D(GL_TEXTURE_2D, 1, formats[i], w, h);
      if (i < 3) {
        glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0 + i, GL_TEXTURE_2D, tex[i], 0);
      }
    }
    glGenRenderbuffers(1, &depth_rb);
    glBindRenderbuffer(GL_RENDERBUFFER, depth_rb);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, w, h);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_rb);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
      throw std::runtime_error("framebuffer incomplete");
    }
    fbo_w = w;
    fbo_h = h;
  }
};

}  // namespace simip::sim
