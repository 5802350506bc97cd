#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

#include "sim/physics/world.h"
#include "sim/render/renderer_impl.h"
#include "sim/render/shaders.h"

namespace simip::sim {

using gl::Link;

namespace {

/// Blinn-Phong exponent of a roughness (the usual Beckmann match, 2/r⁴ − 2).
float Shininess(float roughness) {
  const float r = std::clamp(roughness, 0.05f, 1.0f);
  return std::max(1.0f, 2.0f / (r * r * r * r) - 2.0f);
}

constexpr int kShadowMapSize = 1024;
/// The shadow map covers the table and this much above it.
constexpr double kShadowHeightM = 0.5;

/// Orthographic view-projection of the key light (towards `l`), covering the table.
Eigen::Matrix4f LightViewProjection(const Eigen::Vector3f& l, float* extent_m) {
  const Eigen::Vector3f z = l.normalized();
  const Eigen::Vector3f up =
      std::abs(z.y()) < 0.9f ? Eigen::Vector3f::UnitY() : Eigen::Vector3f::UnitX();
  const Eigen::Vector3f x = up.cross(z).normalized(), y = z.cross(x);
  Eigen::Matrix4f V = Eigen::Matrix4f::Identity();
  V.block<1, 3>(0, 0) = x.transpose();
  V.block<1, 3>(1, 0) = y.transpose();
  V.block<1, 3>(2, 0) = z.transpose();
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e9f), hi = -lo;
  for (double cx : {-kTableHalfXPhys, kTableHalfXPhys}) {
    for (double cy : {-kTableHalfYPhys, kTableHalfYPhys}) {
      for (double cz : {0.0, kShadowHeightM}) {
        const Eigen::Vector3f p =
            (V * Eigen::Vector4f(float(cx), float(cy), float(cz), 1)).head<3>();
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
      }
    }
  }
  lo.z() -= 0.05f;
  hi.z() += 0.05f;
  // Orthographic: view z (towards the light) maps to depth, nearest the light smallest.
  Eigen::Matrix4f O = Eigen::Matrix4f::Identity();
  O(0, 0) = 2 / (hi.x() - lo.x());
  O(0, 3) = -(hi.x() + lo.x()) / (hi.x() - lo.x());
  O(1, 1) = 2 / (hi.y() - lo.y());
  O(1, 3) = -(hi.y() + lo.y()) / (hi.y() - lo.y());
  O(2, 2) = -2 / (hi.z() - lo.z());
  O(2, 3) = (hi.z() + lo.z()) / (hi.z() - lo.z());
  *extent_m = std::max(hi.x() - lo.x(), hi.y() - lo.y());
  return O * V;
}

}  // namespace

void Renderer::Impl::EnsureLookPrograms() {
  if (shadow_program) return;
  shadow_program = Link(shaders::kShadowVertexShader, shaders::kShadowFragmentShader);
  shadow_M = glGetUniformLocation(shadow_program, "u_M");
  shadow_VP = glGetUniformLocation(shadow_program, "u_shadow_VP");
  background_program = Link(shaders::kBackgroundVertexShader, shaders::kBackgroundShadeShader);
  background_ray = glGetUniformLocation(background_program, "u_ray");
  background_tex = glGetUniformLocation(background_program, "u_tex");
  glGenVertexArrays(1, &empty_vao);
}

void Renderer::Impl::DrawLook(const Camera& camera, const Eigen::Matrix4f& V,
                              const Eigen::Matrix4f& P, const Eigen::Vector3f& cam,
                              const Eigen::Vector3f& light, bool table_fills_view,
                              int amodal_count) {
  if (look.background && !table_fills_view) {
    // Colour only: no label, no depth.
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_CULL_FACE);
    glDepthMask(GL_FALSE);
    glColorMaski(1, GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
    glColorMaski(2, GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
    glUseProgram(background_program);
    Eigen::Matrix3f ndc_to_ray;
    ndc_to_ray << P(0, 0), P(0, 1), P(0, 2), 0, P(1, 1), P(1, 2), 0, 0, 1;
    const Eigen::Matrix3f ray = camera.X_WC.linear().cast<float>() * ndc_to_ray.inverse();
    glUniformMatrix3fv(background_ray, 1, GL_FALSE, ray.data());
    glUniform1i(background_tex, 0);
    glBindTexture(GL_TEXTURE_2D, LookTextureFor(look.background).id);
    glBindVertexArray(empty_vao);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glColorMaski(1, GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    glColorMaski(2, GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    glDepthMask(GL_TRUE);
    glEnable(GL_DEPTH_TEST);
    glEnable(GL_CULL_FACE);
  }
  ++look_frame;
  look_V = V;
  look_P = P;
  look_cam = cam;
  look_light = light;
  if (look.shadows) {
    glActiveTexture(GL_TEXTURE1);
    glBindTexture(GL_TEXTURE_2D, shadow_tex);
    glActiveTexture(GL_TEXTURE0);
  }
  // Per draw: the model, the labels, the tint, after the surface's program is current.
  auto set_draw = [&](const ShadeProgram& p, const Eigen::Isometry3d& X, GLuint instance,
                      GLuint cls, GLuint bit, const Eigen::Vector3f& tint) {
    const Eigen::Matrix4f M = X.matrix().cast<float>();
    glUniformMatrix4fv(p.M, 1, GL_FALSE, M.data());
    glUniform1ui(p.instance, instance);
    glUniform1ui(p.cls, cls);
    glUniform1ui(p.bit, bit);
    glUniform3fv(p.tint, 1, tint.data());
  };
  auto draw_table = [&] {
    const ShadeProgram& p = UseLookProgram(look.table, 0);
    set_draw(p, Eigen::Isometry3d::Identity(), 0, 0, 0, appearance.table_color);
    glBindVertexArray(table.vao);
    glDrawElements(GL_TRIANGLES, table.count, GL_UNSIGNED_INT, nullptr);
  };
  if (!table_fills_view) draw_table();
  const Eigen::Vector3f one = Eigen::Vector3f::Ones();
  for (size_t i = 0; i < drawables.size(); ++i) {
    const Drawable& d = drawables[i];
    const GpuMesh& g = meshes.at(d.asset);
    if (!g.closed) glDisable(GL_CULL_FACE);
    glBindVertexArray(g.vao);
    const GLuint bit = static_cast<int>(i) < amodal_count ? 1u << i : 0u;
    const Material& mat = look.MaterialOf(d.instance, d.cls == ObjectClass::kBox);
    for (const GpuRange& r : g.ranges) {
      const ShadeProgram& p = UseLookProgram(mat, r.texture);
      set_draw(p, d.X_WO, static_cast<GLuint>(d.instance), static_cast<GLuint>(d.cls), bit, one);
      glDrawElements(GL_TRIANGLES, r.count, GL_UNSIGNED_INT,
                     reinterpret_cast<void*>(static_cast<uintptr_t>(r.first) * sizeof(uint32_t)));
    }
    if (!g.closed) glEnable(GL_CULL_FACE);
  }
  if (table_fills_view) {
    // The table last and in colour only: its labels and depth stay the flat path's (none,
    // analytic), and it is shaded only where no object hides it.
    glColorMaski(1, GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
    glColorMaski(2, GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
    draw_table();
    glColorMaski(1, GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    glColorMaski(2, GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  }
}

const LookTexture& Renderer::Impl::LookTextureFor(const std::shared_ptr<const TextureImage>& t) {
  auto it = look_textures.find(t.get());
  if (it != look_textures.end()) return it->second;
  LookTexture lt;
  lt.image = t;
  lt.id = TextureFor(*t);
  // One mip level per sample (bilinear, not trilinear): half the texel fetches of a look
  // texture, which covers the whole table.
  glBindTexture(GL_TEXTURE_2D, lt.id);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_NEAREST);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (size_t i = 0; i + 2 < t->rgb.size(); i += 3) {
    for (int c = 0; c < 3; ++c) {
      const double v = t->rgb[i + c] / 255.0;
      sum[c] += v * v;
    }
  }
  const double n = std::max<double>(1.0, static_cast<double>(t->rgb.size() / 3));
  lt.mean = (sum / n).cast<float>();
  return look_textures.emplace(t.get(), lt).first->second;
}

void Renderer::Impl::RenderShadowMap() {
  if (!shadow_dirty) return;
  if (!shadow_fbo) {
    glGenFramebuffers(1, &shadow_fbo);
    glGenTextures(1, &shadow_tex);
    glBindTexture(GL_TEXTURE_2D, shadow_tex);
    glTexStorage2D(GL_TEXTURE_2D, 1, GL_DEPTH_COMPONENT24, kShadowMapSize, kShadowMapSize);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_BORDER);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_BORDER);
    const GLfloat white[4] = {1, 1, 1, 1};
    glTexParameterfv(GL_TEXTURE_2D, GL_TEXTURE_BORDER_COLOR, white);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_MODE, GL_COMPARE_REF_TO_TEXTURE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_FUNC, GL_LEQUAL);
    glBindFramebuffer(GL_FRAMEBUFFER, shadow_fbo);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, shadow_tex, 0);
    glDrawBuffer(GL_NONE);
    glReadBuffer(GL_NONE);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
      throw std::runtime_error("shadow framebuffer incomplete");
    }
  }
  glBindFramebuffer(GL_FRAMEBUFFER, shadow_fbo);
  glViewport(0, 0, kShadowMapSize, kShadowMapSize);
  glDisable(GL_CULL_FACE);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glClearDepth(1.0);
  glClear(GL_DEPTH_BUFFER_BIT);
  glEnable(GL_POLYGON_OFFSET_FILL);
  glPolygonOffset(1.5f, 2.0f);
  shadow_VP_matrix = LightViewProjection(appearance.light_dir_W.cast<float>(), &shadow_extent_m);
  glUseProgram(shadow_program);
  glUniformMatrix4fv(shadow_VP, 1, GL_FALSE, shadow_VP_matrix.data());
  for (const Drawable& d : drawables) {
    const GpuMesh& g = meshes.at(d.asset);
    const Eigen::Matrix4f M = d.X_WO.matrix().cast<float>();
    glUniformMatrix4fv(shadow_M, 1, GL_FALSE, M.data());
    glBindVertexArray(g.vao);
    glDrawElements(GL_TRIANGLES, g.count, GL_UNSIGNED_INT, nullptr);
  }
  glDisable(GL_POLYGON_OFFSET_FILL);
  glBindVertexArray(0);
  shadow_dirty = false;
}

const ShadeProgram& Renderer::Impl::UseLookProgram(const Material& mat, GLuint own) {
  const int tex_mode = own ? 1 : mat.texture ? 2 : 0;
  const bool specular = mat.specular > 0;
  const int variant = tex_mode * 4 + (look.shadows ? 2 : 0) + (specular ? 1 : 0);
  ShadeProgram& p = look_programs[variant];
  if (!p.id) {
    const std::string fragment = "#version 450 core\n#define TEX_MODE " + std::to_string(tex_mode) +
                                 "\n#define SHADOWS " + (look.shadows ? "1" : "0") +
                                 "\n#define SPECULAR " + (specular ? "1" : "0") + "\n" +
                                 shaders::kLookShadeShaderBody;
    p = ShadeProgram::Make(Link(shaders::kLookVertexShader, fragment.c_str()));
  }
  glUseProgram(p.id);
  if (look_program_frame[variant] != look_frame) {
    look_program_frame[variant] = look_frame;
    glUniformMatrix4fv(p.V, 1, GL_FALSE, look_V.data());
    glUniformMatrix4fv(p.P, 1, GL_FALSE, look_P.data());
    glUniform3fv(p.light, 1, look_light.data());
    glUniform3fv(p.cam, 1, look_cam.data());
    glUniform1f(p.ambient, appearance.ambient);
    glUniform1f(p.diffuse, appearance.diffuse);
    glUniform1i(p.tex, 0);
    glUniform1i(p.shadow_map, 1);
    glUniform1f(p.soft, look.shadow_soft_m / shadow_extent_m);
    glUniformMatrix4fv(p.shadow_VP, 1, GL_FALSE, shadow_VP_matrix.data());
  }
  glUniform1f(p.specular, mat.specular);
  glUniform1f(p.shininess, Shininess(mat.roughness));
  if (own) {
    glBindTexture(GL_TEXTURE_2D, own);
    glUniform1i(p.tex_is_color, 1);
  } else if (mat.texture) {
    const LookTexture& t = LookTextureFor(mat.texture);
    glBindTexture(GL_TEXTURE_2D, t.id);
    glUniform1i(p.tex_is_color, mat.replace_color ? 1 : 0);
    glUniform3fv(p.tex_mean, 1, t.mean.data());
    glUniform1f(p.tex_scale, 1.0f / std::max(mat.texture_size_m, 1e-3f));
  }
  return p;
}

void Renderer::Impl::RenderChannels(const Eigen::Matrix4f& V, const Eigen::Matrix4f& P, View& view,
                                    bool want_normals, bool want_nocs) {
  if (!channels_program) {
    channels_program = Link(shaders::kChannelsVertexShader, shaders::kChannelsShadeShader);
    ch_M = glGetUniformLocation(channels_program, "u_M");
    ch_V = glGetUniformLocation(channels_program, "u_V");
    ch_P = glGetUniformLocation(channels_program, "u_P");
    ch_center = glGetUniformLocation(channels_program, "u_nocs_center");
    ch_scale = glGetUniformLocation(channels_program, "u_nocs_scale");
    ch_object = glGetUniformLocation(channels_program, "u_is_object");
  }
  const int w = fbo_w, h = fbo_h;
  if (!channels_fbo || channels_w != w || channels_h != h) {
    if (channels_fbo) {
      glDeleteFramebuffers(1, &channels_fbo);
      glDeleteTextures(2, channels_tex);
    }
    glGenFramebuffers(1, &channels_fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, channels_fbo);
    glGenTextures(2, channels_tex);
    for (int i = 0; i < 2; ++i) {
      glBindTexture(GL_TEXTURE_2D, channels_tex[i]);
      glTexStorage2D(GL_TEXTURE_2D, 1, GL_RGBA16, w, h);
      glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0 + i, GL_TEXTURE_2D,
                             channels_tex[i], 0);
    }
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_rb);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
      throw std::runtime_error("channels framebuffer incomplete");
    }
    channels_w = w;
    channels_h = h;
  }
  glBindFramebuffer(GL_FRAMEBUFFER, channels_fbo);
  const GLenum bufs[2] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
  glDrawBuffers(2, bufs);
  const GLfloat zero[4] = {0, 0, 0, 0};
  glClearBufferfv(GL_COLOR, 0, zero);
  glClearBufferfv(GL_COLOR, 1, zero);
  glClear(GL_DEPTH_BUFFER_BIT);
  glUseProgram(channels_program);
  glUniformMatrix4fv(ch_V, 1, GL_FALSE, V.data());
  glUniformMatrix4fv(ch_P, 1, GL_FALSE, P.data());
  auto draw = [&](const GpuMesh& g, const Eigen::Isometry3d& X, bool object,
                  const Eigen::Vector3f& center, float scale) {
    const Eigen::Matrix4f M = X.matrix().cast<float>();
    glUniformMatrix4fv(ch_M, 1, GL_FALSE, M.data());
    glUniform3fv(ch_center, 1, center.data());
    glUniform1f(ch_scale, scale);
    glUniform1i(ch_object, object ? 1 : 0);
    if (!g.closed) glDisable(GL_CULL_FACE);
    glBindVertexArray(g.vao);
    glDrawElements(GL_TRIANGLES, g.count, GL_UNSIGNED_INT, nullptr);
    if (!g.closed) glEnable(GL_CULL_FACE);
  };
  draw(table, Eigen::Isometry3d::Identity(), false, Eigen::Vector3f::Zero(), 0.0f);
  for (const Drawable& d : drawables) {
    const Eigen::AlignedBox3d b = catalogue->Get(d.asset).LocalBounds();
    const double diag = std::max(b.diagonal().norm(), 1e-6);
    draw(meshes.at(d.asset), d.X_WO, true, b.center().cast<float>(),
         static_cast<float>(1.0 / diag));
  }
  // RGBA 16-bit read back; the views keep x, y, z as OpenCV's B, G, R would be written to a
  // PNG's red, green, blue: stored (z, y, x).
  auto read = [&](int attachment, cv::Mat& out) {
    cv::Mat rgba(h, w, CV_16UC4);
    glReadBuffer(GL_COLOR_ATTACHMENT0 + attachment);
    glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_SHORT, rgba.data);
    cv::cvtColor(rgba, out, cv::COLOR_RGBA2BGR);
  };
  glPixelStorei(GL_PACK_ALIGNMENT, 2);
  if (want_normals) read(0, view.normals);
  if (want_nocs) read(1, view.nocs);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
}

}  // namespace simip::sim
