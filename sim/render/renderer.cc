#include "sim/render/renderer.h"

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
#include "sim/render/renderer_impl.h"
#include "sim/render/shaders.h"

namespace simip::sim {

namespace gl {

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

}  // namespace gl

using gl::Link;

namespace {

constexpr int kMaxAmodalObjects = 32;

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

Renderer::Renderer(const AssetCatalogue& catalogue) : impl_(std::make_unique<Impl>()) {
  impl_->catalogue = &catalogue;
  LoadGl();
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
  impl_->shade = Link(shaders::kVertexShader, shaders::kShadeShader);
  impl_->plain = ShadeProgram::Make(impl_->shade);
  impl_->textured =
      ShadeProgram::Make(Link(shaders::kTexturedVertexShader, shaders::kTexturedShadeShader));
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

void Renderer::SetScene(std::vector<Drawable> drawables, const Appearance& appearance,
                        const Look& look) {
  impl_->MakeCurrent();
  if (look.on) impl_->EnsureLookPrograms();
  for (const auto& d : drawables) {
    if (d.instance < 1 || d.instance > 65535) throw std::invalid_argument("bad instance id");
    impl_->MeshFor(d.asset);
  }
  impl_->drawables = std::move(drawables);
  impl_->appearance = appearance;
  impl_->look = look;
  impl_->shadow_dirty = true;
}

View Renderer::Render(const Camera& camera, const RenderFlags& flags) {
  Impl& m = *impl_;
  m.MakeCurrent();
  if (m.look.on && m.look.shadows) m.RenderShadowMap();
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

  const int amodal_count =
      amodal ? std::min<int>(static_cast<int>(m.drawables.size()), kMaxAmodalObjects) : 0;
  if (m.look.on) {
    m.DrawLook(camera, V, P, cam, light, table_fills_view, amodal_count);
  } else {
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
  if (flags.normals || flags.nocs) m.RenderChannels(V, P, view, flags.normals, flags.nocs);
  glBindVertexArray(0);
  if (glGetError() != GL_NO_ERROR) throw std::runtime_error("OpenGL error while rendering");
  return view;
}

}  // namespace simip::sim
