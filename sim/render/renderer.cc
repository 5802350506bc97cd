#include "sim/render/renderer.h"

#define GL_GLEXT_PROTOTYPES 1
#include <GL/gl.h>
#include <GL/glext.h>
#include <GL/osmesa.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <exception>
#include <map>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <thread>

#include "core/rng.h"
#include "sim/physics/world.h"
#include "sim/render/mesh.h"

namespace simip::sim {
namespace {

constexpr int kMaxAmodalObjects = 32;

// Inputs and uniforms both vertex stages share.
#define SIMIP_VERTEX_INPUTS                 \
  "layout(location = 0) in vec3 a_pos;\n"   \
  "layout(location = 1) in vec3 a_nrm;\n"   \
  "layout(location = 2) in vec3 a_col;\n"   \
  "layout(location = 3) in uint a_label;\n" \
  "uniform mat4 u_M;\n"                     \
  "uniform mat4 u_V;\n"                     \
  "uniform mat4 u_P;\n"                     \
  "uniform vec3 u_light;\n"                 \
  "uniform vec3 u_cam;\n"                   \
  "uniform float u_ambient;\n"              \
  "uniform float u_diffuse;\n"              \
  "uniform vec3 u_tint;\n"                  \
  "uniform uint u_instance;\n"              \
  "uniform uint u_class;\n"

// Lighting is computed per vertex (the meshes' flat faces have one normal per face, so only the
// apple's sphere is interpolated differently from per-pixel shading); the fragment shader only
// writes the targets, which keeps llvmpipe's per-fragment work to four interpolants.
const char* kVertexShader = "#version 450 core\n" SIMIP_VERTEX_INPUTS R"(out vec3 v_rgb;
out float v_depth;
flat out uint v_label;
void main() {
  vec4 pw = u_M * vec4(a_pos, 1.0);
  vec4 pc = u_V * pw;
  vec3 n = normalize(mat3(u_M) * a_nrm);
  if (dot(n, u_cam - pw.xyz) < 0.0) n = -n;
  float d = max(dot(n, u_light), 0.0);
  v_rgb = sqrt(clamp(a_col * u_tint * (u_ambient + u_diffuse * d), 0.0, 1.0));
  v_label = u_instance | (u_class << 16) | ((a_label & 15u) << 24) |
            (((a_label >> 8) & 15u) << 28);
  v_depth = pc.z;
  gl_Position = u_P * pc;
}
)";

const char* kShadeShader = R"(#version 450 core
in vec3 v_rgb;
in float v_depth;
flat in uint v_label;
uniform uint u_bit;
layout(r32ui, binding = 0) uniform uimage2D u_amodal;
layout(location = 0) out vec4 o_color;
layout(location = 1) out uint o_label;
layout(location = 2) out float o_depth;
void main() {
  o_color = vec4(v_rgb, 1.0);
  o_label = v_label;
  o_depth = v_depth;
  // Amodal masks in the same pass: without early_fragment_tests the depth test runs after the
  // shader, so hidden fragments still set their object's bit.
  if (u_bit != 0u) imageAtomicOr(u_amodal, ivec2(gl_FragCoord.xy), u_bit);
}
)";

// The same pass for textured meshes: the vertex stage passes the light and the texture
// coordinates, the fragment stage multiplies in the texel (sRGB, squared to linear as the
// output's square root expects). Labels, depth and amodal bits are written exactly as above.
const char* kTexturedVertexShader =
    "#version 450 core\n" SIMIP_VERTEX_INPUTS R"(layout(location = 4) in vec2 a_uv;
out vec3 v_lit;
out vec2 v_uv;
out float v_depth;
flat out uint v_label;
void main() {
  vec4 pw = u_M * vec4(a_pos, 1.0);
  vec4 pc = u_V * pw;
  vec3 n = normalize(mat3(u_M) * a_nrm);
  if (dot(n, u_cam - pw.xyz) < 0.0) n = -n;
  float d = max(dot(n, u_light), 0.0);
  v_lit = a_col * u_tint * (u_ambient + u_diffuse * d);
  v_uv = vec2(a_uv.x, 1.0 - a_uv.y);
  v_label = u_instance | (u_class << 16) | ((a_label & 15u) << 24) |
            (((a_label >> 8) & 15u) << 28);
  v_depth = pc.z;
  gl_Position = u_P * pc;
}
)";

const char* kTexturedShadeShader = R"(#version 450 core
in vec3 v_lit;
in vec2 v_uv;
in float v_depth;
flat in uint v_label;
uniform uint u_bit;
uniform sampler2D u_tex;
layout(r32ui, binding = 0) uniform uimage2D u_amodal;
layout(location = 0) out vec4 o_color;
layout(location = 1) out uint o_label;
layout(location = 2) out float o_depth;
void main() {
  vec3 t = texture(u_tex, v_uv).rgb;
  o_color = vec4(sqrt(clamp(t * t * v_lit, 0.0, 1.0)), 1.0);
  o_label = v_label;
  o_depth = v_depth;
  if (u_bit != 0u) imageAtomicOr(u_amodal, ivec2(gl_FragCoord.xy), u_bit);
}
)";

GLuint Compile(GLenum type, const char* src) {
  GLuint s = glCreateShader(type);
  glShaderSource(s, 1, &src, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048];
    glGetShaderInfoLog(s, sizeof log, nullptr, log);
    throw std::runtime_error(std::string("shader compile failed: ") + log);
  }
  return s;
}

GLuint Link(const char* vs, const char* fs) {
  GLuint p = glCreateProgram();
  GLuint v = Compile(GL_VERTEX_SHADER, vs), f = Compile(GL_FRAGMENT_SHADER, fs);
  glAttachShader(p, v);
  glAttachShader(p, f);
  glLinkProgram(p);
  GLint ok = 0;
  glGetProgramiv(p, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[2048];
    glGetProgramInfoLog(p, sizeof log, nullptr, log);
    throw std::runtime_error(std::string("shader link failed: ") + log);
  }
  glDeleteShader(v);
  glDeleteShader(f);
  return p;
}

/// OpenGL projection from pinhole intrinsics. Pixel row v maps to window row v (no y flip),
/// so glReadPixels returns the image top row first. The mirror this implies turns the meshes'
/// counter-clockwise front faces clockwise on screen (glFrontFace(GL_CW)).
Eigen::Matrix4f Projection(const Camera& c) {
  const double W = c.width, H = c.height, n = c.near_m, f = c.far_m;
  const double fx = c.K(0, 0), fy = c.K(1, 1), cx = c.K(0, 2), cy = c.K(1, 2), s = c.K(0, 1);
  Eigen::Matrix4d P = Eigen::Matrix4d::Zero();
  P(0, 0) = 2 * fx / W;
  P(0, 1) = 2 * s / W;
  P(0, 2) = 2 * (cx + 0.5) / W - 1;
  P(1, 1) = 2 * fy / H;
  P(1, 2) = 2 * (cy + 0.5) / H - 1;
  P(2, 2) = (f + n) / (f - n);
  P(2, 3) = -2 * f * n / (f - n);
  P(3, 2) = 1;
  return P.cast<float>();
}

/// True if every pixel of `c` sees the table top (z = 0 within the physical table).
bool TableFillsView(const Camera& c) {
  for (double u : {0.0, c.width - 1.0}) {
    for (double v : {0.0, c.height - 1.0}) {
      const auto hit = c.IntersectPlaneZ(u, v, 0.0);
      if (!hit || std::abs(hit->x()) >= kTableHalfXPhys || std::abs(hit->y()) >= kTableHalfYPhys) {
        return false;
      }
    }
  }
  return true;
}

/// Depth (camera z) of the plane z = 0 where nothing else was drawn. The ray through (u, v)
/// is d_C = K⁻¹ (u, v, 1); it meets the plane at z_C = −o_z / (R d_C)_z, whose denominator is
/// affine in u and v.
void FillTableDepth(const Camera& c, cv::Mat& depth) {
  const Eigen::Matrix3d M = c.X_WC.linear() * c.K.inverse();
  const double oz = c.X_WC.translation().z();
  const double a = M(2, 0), b = M(2, 1), k = M(2, 2);
  for (int v = 0; v < depth.rows; ++v) {
    float* row = depth.ptr<float>(v);
    for (int u = 0; u < depth.cols; ++u) {
      if (row[u] == 0.0f) row[u] = static_cast<float>(-oz / (a * u + b * v + k));
    }
  }
}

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
    return p;
  }
};

}  // namespace

Appearance Appearance::Random(uint64_t seed) {
  Rng rng(Rng::Derive(seed, 0xA99E));
  Appearance a;
  const float base = static_cast<float>(rng.Uniform(0.55, 0.88));
  a.table_color = Eigen::Vector3f(base * static_cast<float>(rng.Uniform(0.92, 1.08)),
                                  base * static_cast<float>(rng.Uniform(0.92, 1.04)),
                                  base * static_cast<float>(rng.Uniform(0.85, 1.0)));
  a.light_dir_W = Eigen::Vector3d(rng.Uniform(-0.6, 0.6), rng.Uniform(-0.6, 0.6), 1.0);
  a.ambient = static_cast<float>(rng.Uniform(0.35, 0.55));
  a.diffuse = static_cast<float>(rng.Uniform(0.45, 0.7));
  return a;
}

struct Renderer::Impl {
  const AssetCatalogue* catalogue = nullptr;
  OSMesaContext ctx = nullptr;
  unsigned char dummy[4 * 4 * 4] = {};
  GLuint shade = 0;
  ShadeProgram plain, textured;
  std::map<const TextureImage*, GLuint> textures;
  GLuint fbo = 0, tex[4] = {}, depth_rb = 0;
  int fbo_w = 0, fbo_h = 0;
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

Renderer::Renderer(const AssetCatalogue& catalogue) : impl_(std::make_unique<Impl>()) {
  impl_->catalogue = &catalogue;
  const int attribs[] = {OSMESA_FORMAT,
                         OSMESA_RGBA,
                         OSMESA_DEPTH_BITS,
                         24,
                         OSMESA_PROFILE,
                         OSMESA_CORE_PROFILE,
                         OSMESA_CONTEXT_MAJOR_VERSION,
                         4,
                         OSMESA_CONTEXT_MINOR_VERSION,
                         5,
                         0};
  impl_->ctx = OSMesaCreateContextAttribs(attribs, nullptr);
  if (!impl_->ctx) throw std::runtime_error("cannot create an OSMesa OpenGL 4.5 core context");
  impl_->MakeCurrent();
  impl_->shade = Link(kVertexShader, kShadeShader);
  impl_->plain = ShadeProgram::Make(impl_->shade);
  impl_->textured = ShadeProgram::Make(Link(kTexturedVertexShader, kTexturedShadeShader));
  impl_->table = impl_->Upload(
      BuildTableMesh(kTableHalfXPhys, kTableHalfYPhys, Eigen::Vector3f(1.0f, 1.0f, 1.0f)));
}

Renderer::~Renderer() {
  if (impl_->ctx) OSMesaDestroyContext(impl_->ctx);
}

std::string Renderer::GlInfo() {
  impl_->MakeCurrent();
  auto str = [](GLenum e) {
    const GLubyte* s = glGetString(e);
    return s ? std::string(reinterpret_cast<const char*>(s)) : std::string("?");
  };
  return str(GL_VENDOR) + " | " + str(GL_RENDERER) + " | " + str(GL_VERSION);
}

size_t Renderer::triangles() const {
  size_t n = impl_->table.triangles;
  for (const auto& d : impl_->drawables) {
    auto it = impl_->meshes.find(d.asset);
    if (it != impl_->meshes.end()) n += it->second.triangles;
  }
  return n;
}

void Renderer::SetScene(std::vector<Drawable> drawables, const Appearance& appearance) {
  impl_->MakeCurrent();
  for (const auto& d : drawables) {
    if (d.instance < 1 || d.instance > 65535) throw std::invalid_argument("bad instance id");
    impl_->MeshFor(d.asset);
  }
  impl_->drawables = std::move(drawables);
  impl_->appearance = appearance;
}

View Renderer::Render(const Camera& camera, const RenderFlags& flags) {
  Impl& m = *impl_;
  m.MakeCurrent();
  const int w = camera.width, h = camera.height;
  m.EnsureFbo(w, h);
  glBindFramebuffer(GL_FRAMEBUFFER, m.fbo);
  glViewport(0, 0, w, h);
  // Every mesh is closed and consistently wound, so the first surface along any ray is a front
  // face: culling back faces changes no pixel (nor any amodal silhouette) and halves the
  // fragment work.
  glEnable(GL_CULL_FACE);
  glCullFace(GL_BACK);
  glFrontFace(GL_CW);
  glDisable(GL_DITHER);

  const Eigen::Matrix4f P = Projection(camera);
  const Eigen::Matrix4f V = camera.X_WC.inverse().matrix().cast<float>();
  const Eigen::Vector3f cam = camera.X_WC.translation().cast<float>();
  const Eigen::Vector3f light = m.appearance.light_dir_W.normalized().cast<float>();

  // When the table fills the whole view (the top camera), its pixels are a flat Lambertian
  // plane: constant colour and an analytic depth. Clearing to that colour instead of shading
  // a full-screen quad halves llvmpipe's fragment work.
  const bool table_fills_view = TableFillsView(camera);
  const GLenum pass1[3] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1, GL_COLOR_ATTACHMENT2};
  glDrawBuffers(3, pass1);
  Eigen::Vector3f bg = m.appearance.background_color;
  if (table_fills_view) {
    const float lit = m.appearance.ambient + m.appearance.diffuse * std::max(light.z(), 0.0f);
    bg = (m.appearance.table_color * lit).cwiseMin(1.0f);
  }
  const GLfloat bgc[4] = {std::sqrt(bg.x()), std::sqrt(bg.y()), std::sqrt(bg.z()), 1.0f};
  const GLuint zero_u[4] = {0, 0, 0, 0};
  const GLfloat zero_f[4] = {0, 0, 0, 0};
  glClearBufferfv(GL_COLOR, 0, bgc);
  glClearBufferuiv(GL_COLOR, 1, zero_u);
  glClearBufferfv(GL_COLOR, 2, zero_f);
  const bool amodal = flags.amodal && !m.drawables.empty();
  if (amodal) {
    glClearTexImage(m.tex[3], 0, GL_RED_INTEGER, GL_UNSIGNED_INT, zero_u);
    glBindImageTexture(0, m.tex[3], 0, GL_FALSE, 0, GL_READ_WRITE, GL_R32UI);
  }
  glClearDepth(1.0);
  glClear(GL_DEPTH_BUFFER_BIT);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);

  const Eigen::Vector3f one = Eigen::Vector3f::Ones();
  for (const ShadeProgram* p : {&m.textured, &m.plain}) {
    glUseProgram(p->id);
    glUniformMatrix4fv(p->V, 1, GL_FALSE, V.data());
    glUniformMatrix4fv(p->P, 1, GL_FALSE, P.data());
    glUniform3fv(p->light, 1, light.data());
    glUniform3fv(p->cam, 1, cam.data());
    glUniform1f(p->ambient, m.appearance.ambient);
    glUniform1f(p->diffuse, m.appearance.diffuse);
    glUniform1ui(p->bit, 0);
    glUniform3fv(p->tint, 1, one.data());
    if (p->tex >= 0) glUniform1i(p->tex, 0);
  }
  // The table mesh is white and tinted by the appearance; objects are not tinted.
  const ShadeProgram& plain = m.plain;
  glUniform1ui(plain.instance, 0);
  glUniform1ui(plain.cls, 0);
  glUniform3fv(plain.tint, 1, m.appearance.table_color.data());
  auto set_model = [](const ShadeProgram& p, const Eigen::Isometry3d& X) {
    const Eigen::Matrix4f M = X.matrix().cast<float>();
    glUniformMatrix4fv(p.M, 1, GL_FALSE, M.data());
  };
  if (!table_fills_view) {
    set_model(plain, Eigen::Isometry3d::Identity());
    glBindVertexArray(m.table.vao);
    glDrawElements(GL_TRIANGLES, m.table.count, GL_UNSIGNED_INT, nullptr);
  }
  glUniform3fv(plain.tint, 1, one.data());
  const int amodal_count =
      amodal ? std::min<int>(static_cast<int>(m.drawables.size()), kMaxAmodalObjects) : 0;
  const ShadeProgram* current = &plain;
  for (size_t i = 0; i < m.drawables.size(); ++i) {
    const Drawable& d = m.drawables[i];
    const GpuMesh& g = m.meshes.at(d.asset);
    // A user's mesh may be open or inconsistently wound: draw both sides.
    if (!g.closed) glDisable(GL_CULL_FACE);
    glBindVertexArray(g.vao);
    for (const GpuRange& r : g.ranges) {
      const ShadeProgram& p = r.texture ? m.textured : plain;
      if (&p != current) {
        glUseProgram(p.id);
        current = &p;
      }
      if (r.texture) glBindTexture(GL_TEXTURE_2D, r.texture);
      glUniform1ui(p.instance, static_cast<GLuint>(d.instance));
      glUniform1ui(p.cls, static_cast<GLuint>(d.cls));
      glUniform1ui(p.bit, static_cast<int>(i) < amodal_count ? 1u << i : 0u);
      set_model(p, d.X_WO);
      glDrawElements(GL_TRIANGLES, r.count, GL_UNSIGNED_INT,
                     reinterpret_cast<void*>(static_cast<uintptr_t>(r.first) * sizeof(uint32_t)));
    }
    if (!g.closed) glEnable(GL_CULL_FACE);
  }

  View view;
  view.camera = camera;
  // Read every target first (the GL calls stay on this thread), then unpack on two threads:
  // llvmpipe's threads are idle by now, and the two halves write disjoint images.
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  // RGBA is llvmpipe's native layout: reading it is a copy, reading BGR a slow conversion.
  cv::Mat rgba(h, w, CV_8UC4);
  glReadBuffer(GL_COLOR_ATTACHMENT0);
  glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data);
  cv::Mat packed, bits;
  if (flags.labels) {
    packed.create(h, w, CV_32SC1);
    glReadBuffer(GL_COLOR_ATTACHMENT1);
    glReadPixels(0, 0, w, h, GL_RED_INTEGER, GL_UNSIGNED_INT, packed.data);
    view.depth.create(h, w, CV_32FC1);
    glReadBuffer(GL_COLOR_ATTACHMENT2);
    glReadPixels(0, 0, w, h, GL_RED, GL_FLOAT, view.depth.data);
  }
  if (amodal) {
    glMemoryBarrier(GL_TEXTURE_UPDATE_BARRIER_BIT);
    bits.create(h, w, CV_32SC1);
    glBindTexture(GL_TEXTURE_2D, m.tex[3]);
    glGetTexImage(GL_TEXTURE_2D, 0, GL_RED_INTEGER, GL_UNSIGNED_INT, bits.data);
    for (int i = 0; i < amodal_count; ++i) {
      view.amodal[m.drawables[i].instance] = cv::Mat(h, w, CV_8UC1);
    }
  }
  const size_t n = static_cast<size_t>(w) * h;

  auto unpack_labels = [&] {
    cv::cvtColor(rgba, view.rgb, cv::COLOR_RGBA2BGR);
    if (!flags.labels) return;
    view.instance.create(h, w, CV_16UC1);
    view.class_id.create(h, w, CV_8UC1);
    view.affordance.create(h, w, CV_8UC1);
    view.part.create(h, w, CV_8UC1);
    const auto* src = reinterpret_cast<const uint32_t*>(packed.data);
    auto* inst = reinterpret_cast<uint16_t*>(view.instance.data);
    uint8_t* cls = view.class_id.data;
    uint8_t* aff = view.affordance.data;
    uint8_t* part = view.part.data;
    if (table_fills_view) FillTableDepth(camera, view.depth);
    for (size_t i = 0; i < n; ++i) {
      const uint32_t v = src[i];
      // Instance 16 bits, class 8, affordance 4, compartment 4 (a box has at most 6).
      inst[i] = static_cast<uint16_t>(v & 0xFFFF);
      cls[i] = static_cast<uint8_t>((v >> 16) & 0xFF);
      aff[i] = static_cast<uint8_t>((v >> 24) & 0xF);
      part[i] = static_cast<uint8_t>(v >> 28);
    }
  };
  auto unpack_amodal = [&] {
    if (!amodal) return;
    std::vector<uint8_t*> dst(amodal_count);
    for (int i = 0; i < amodal_count; ++i) {
      cv::Mat& mask = view.amodal[m.drawables[i].instance];
      mask.setTo(0);
      dst[i] = mask.data;
    }
    const auto* b = reinterpret_cast<const uint32_t*>(bits.data);
    for (size_t p = 0; p < n; ++p) {
      uint32_t v = b[p];
      while (v) {
        const int i = __builtin_ctz(v);
        dst[i][p] = 255;
        v &= v - 1;
      }
    }
  };
  if (amodal) {
    std::exception_ptr failure;
    std::thread helper([&] {
      try {
        unpack_amodal();
      } catch (...) {
        failure = std::current_exception();
      }
    });
    try {
      unpack_labels();
    } catch (...) {
      helper.join();
      throw;
    }
    helper.join();
    if (failure) std::rethrow_exception(failure);
  } else {
    unpack_labels();
  }
  glBindVertexArray(0);
  if (glGetError() != GL_NO_ERROR) throw std::runtime_error("OpenGL error while rendering");
  return view;
}

}  // namespace simip::sim
