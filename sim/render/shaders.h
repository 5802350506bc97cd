#pragma once
// GLSL sources of the renderer's programs (sim/render/renderer.cc).

namespace simip::sim::shaders {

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

// The end of every label-writing vertex stage: the packed label word, linear depth, position.
#define SIMIP_VERTEX_LABEL                                                 \
  "  v_label = u_instance | (u_class << 16) | ((a_label & 15u) << 24) |\n" \
  "            (((a_label >> 8) & 15u) << 28);\n"                          \
  "  v_depth = pc.z;\n"                                                    \
  "  gl_Position = u_P * pc;\n"

// The end of every label-writing fragment stage. Amodal masks in the same pass: without
// early_fragment_tests the depth test runs after the shader, so hidden fragments still set
// their object's bit.
#define SIMIP_WRITE_LABELS \
  "  o_label = v_label;\n" \
  "  o_depth = v_depth;\n" \
  "  if (u_bit != 0u) imageAtomicOr(u_amodal, ivec2(gl_FragCoord.xy), u_bit);\n"

// Lighting is computed per vertex (the meshes' flat faces have one normal per face, so only the
// apple's sphere is interpolated differently from per-pixel shading); the fragment shader only
// writes the targets, which keeps llvmpipe's per-fragment work to four interpolants.
inline const char* const kVertexShader =
    "#version 450 core\n" SIMIP_VERTEX_INPUTS R"(out vec3 v_rgb;
out float v_depth;
flat out uint v_label;
void main() {
  vec4 pw = u_M * vec4(a_pos, 1.0);
  vec4 pc = u_V * pw;
  vec3 n = normalize(mat3(u_M) * a_nrm);
  if (dot(n, u_cam - pw.xyz) < 0.0) n = -n;
  float d = max(dot(n, u_light), 0.0);
  v_rgb = sqrt(clamp(a_col * u_tint * (u_ambient + u_diffuse * d), 0.0, 1.0));
)" SIMIP_VERTEX_LABEL "}\n";

inline const char* const kShadeShader = R"(#version 450 core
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
)" SIMIP_WRITE_LABELS "}\n";

// The same pass for textured meshes: the vertex stage passes the light and the texture
// coordinates, the fragment stage multiplies in the texel (sRGB, squared to linear as the
// output's square root expects). Labels, depth and amodal bits are written exactly as above.
inline const char* const kTexturedVertexShader =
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
)" SIMIP_VERTEX_LABEL "}\n";

inline const char* const kTexturedShadeShader = R"(#version 450 core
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
)" SIMIP_WRITE_LABELS "}\n";

// The dataset look (Look::on): per-pixel Blinn-Phong with the key light's shadow map, and a
// texture from the mesh's coordinates or mapped in the object's frame (triplanar). Labels,
// depth and amodal bits are computed and written exactly as by the flat programs above, so
// the look never changes a label.
inline const char* const kLookVertexShader =
    "#version 450 core\n" SIMIP_VERTEX_INPUTS R"(layout(location = 4) in vec2 a_uv;
uniform mat4 u_shadow_VP;
out vec3 v_pos_W;
out vec3 v_nrm_W;
out vec3 v_pos_O;
out vec3 v_nrm_O;
out vec3 v_col;
out vec2 v_uv;
out vec4 v_shadow;
out float v_depth;
flat out uint v_label;
void main() {
  vec4 pw = u_M * vec4(a_pos, 1.0);
  vec4 pc = u_V * pw;
  v_pos_W = pw.xyz;
  v_nrm_W = mat3(u_M) * a_nrm;
  v_pos_O = a_pos;
  v_nrm_O = a_nrm;
  v_col = a_col * u_tint;
  v_uv = vec2(a_uv.x, 1.0 - a_uv.y);
  v_shadow = u_shadow_VP * pw;
)" SIMIP_VERTEX_LABEL "}\n";

// The fragment stage of the look, after "#version 450 core" and three defines: TEX_MODE (0 no
// texture, 1 the mesh's coordinates, 2 triplanar in the object frame), SHADOWS and SPECULAR
// (0 or 1). One program per combination (renderer_look.cc): llvmpipe runs a uniform branch's
// body for every pixel block it cannot rule out, so the table, which covers most of a view,
// would pay for the texture samples and shadow taps of surfaces that have them.
inline const char* const kLookShadeShaderBody = R"(
in vec3 v_pos_W;
in vec3 v_nrm_W;
in vec3 v_pos_O;
in vec3 v_nrm_O;
in vec3 v_col;
in vec2 v_uv;
in vec4 v_shadow;
in float v_depth;
flat in uint v_label;
uniform vec3 u_light;
uniform vec3 u_cam;
uniform float u_ambient;
uniform float u_diffuse;
uniform uint u_bit;
uniform bool u_tex_is_color;   // the texel is the colour (else it modulates it, mean 1)
uniform vec3 u_tex_mean;       // mean linear texel (for modulation)
uniform float u_tex_scale;     // repeats per metre (triplanar)
uniform float u_specular;
uniform float u_shininess;
uniform float u_soft;          // penumbra radius in shadow-map coordinates
uniform sampler2D u_tex;
uniform sampler2DShadow u_shadow_map;
layout(r32ui, binding = 0) uniform uimage2D u_amodal;
layout(location = 0) out vec4 o_color;
layout(location = 1) out uint o_label;
layout(location = 2) out float o_depth;
const vec2 kDisc[4] = vec2[](vec2(-0.94, -0.34), vec2(0.34, -0.94), vec2(0.94, 0.34),
                             vec2(-0.34, 0.94));
vec3 texel() {
#if TEX_MODE == 1
  return texture(u_tex, v_uv).rgb;
#else
  vec3 w = abs(normalize(v_nrm_O));
  w = w / (w.x + w.y + w.z);
  vec3 p = v_pos_O * u_tex_scale;
  // Flat faces take one sample (the branches are the same for a whole face).
  vec3 t = vec3(0.0);
  if (w.x > 0.02) t += w.x * texture(u_tex, p.yz).rgb;
  if (w.y > 0.02) t += w.y * texture(u_tex, p.xz).rgb;
  if (w.z > 0.02) t += w.z * texture(u_tex, p.xy).rgb;
  return t / max(w.x * float(w.x > 0.02) + w.y * float(w.y > 0.02) + w.z * float(w.z > 0.02),
                 1e-3);
#endif
}
void main() {
  vec3 c = v_col;
#if TEX_MODE != 0
  vec3 t = texel();
  t = t * t;
  c = u_tex_is_color ? t : c * (t / max(u_tex_mean, vec3(1e-3)));
#endif
  vec3 n = normalize(v_nrm_W);
  vec3 to_cam = normalize(u_cam - v_pos_W);
  if (dot(n, to_cam) < 0.0) n = -n;
  float d = max(dot(n, u_light), 0.0);
  float lit = 1.0;
#if SHADOWS
  if (d > 0.0) {
    vec3 s = v_shadow.xyz / v_shadow.w * 0.5 + 0.5;
    float bias = 0.0015 + 0.003 * (1.0 - d);
    // Four bilinear percentage-closer taps on a rotated square: a soft penumbra of radius
    // u_soft.
    lit = 0.0;
    for (int i = 0; i < 4; ++i) {
      lit += texture(u_shadow_map, vec3(s.xy + u_soft * kDisc[i], s.z - bias));
    }
    lit *= 0.25;
  }
#endif
  float spec = 0.0;
#if SPECULAR
  if (d > 0.0) {
    vec3 h = normalize(u_light + to_cam);
    spec = u_specular * pow(max(dot(n, h), 0.0), u_shininess);
  }
#endif
  vec3 rgb = c * (u_ambient + u_diffuse * d * lit) + vec3(spec * lit);
  o_color = vec4(sqrt(clamp(rgb, 0.0, 1.0)), 1.0);
)" SIMIP_WRITE_LABELS "}\n";

// Depth from the key light, for the shadow map.
inline const char* const kShadowVertexShader = R"(#version 450 core
layout(location = 0) in vec3 a_pos;
uniform mat4 u_M;
uniform mat4 u_shadow_VP;
void main() { gl_Position = u_shadow_VP * (u_M * vec4(a_pos, 1.0)); }
)";

inline const char* const kShadowFragmentShader = R"(#version 450 core
void main() {}
)";

// What is seen beyond the table: a texture by the direction of each pixel's ray (so the side
// cameras agree), written to the colour target only.
inline const char* const kBackgroundVertexShader = R"(#version 450 core
out vec2 v_ndc;
void main() {
  vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2)) * 2.0 - 1.0;
  v_ndc = p;
  gl_Position = vec4(p, 0.0, 1.0);
}
)";

inline const char* const kBackgroundShadeShader = R"(#version 450 core
in vec2 v_ndc;
uniform mat3 u_ray;   // (ndc.x, ndc.y, 1) → ray direction in the world
uniform sampler2D u_tex;
layout(location = 0) out vec4 o_color;
void main() {
  vec3 d = normalize(u_ray * vec3(v_ndc, 1.0));
  vec2 uv = vec2(atan(d.y, d.x) * 0.47746, asin(clamp(d.z, -1.0, 1.0)) * 0.95493);
  o_color = vec4(texture(u_tex, uv).rgb, 1.0);
}
)";

// The geometry channels (RenderFlags::normals, nocs) in a pass of their own: the surface
// normal in the camera frame (x right, y down, z forward) and the object coordinates
// normalised by the object's bounding box (NOCS: centre 0.5, the box's diagonal 1), both as
// 16-bit unsigned values of (v + 1) / 2 and v.
inline const char* const kChannelsVertexShader = R"(#version 450 core
layout(location = 0) in vec3 a_pos;
layout(location = 1) in vec3 a_nrm;
uniform mat4 u_M;
uniform mat4 u_V;
uniform mat4 u_P;
uniform vec3 u_nocs_center;
uniform float u_nocs_scale;
out vec3 v_nrm_C;
out vec3 v_pos_C;
out vec3 v_nocs;
void main() {
  vec4 pc = u_V * (u_M * vec4(a_pos, 1.0));
  v_pos_C = pc.xyz;
  v_nrm_C = mat3(u_V) * (mat3(u_M) * a_nrm);
  v_nocs = (a_pos - u_nocs_center) * u_nocs_scale + 0.5;
  gl_Position = u_P * pc;
}
)";

inline const char* const kChannelsShadeShader = R"(#version 450 core
in vec3 v_nrm_C;
in vec3 v_pos_C;
in vec3 v_nocs;
uniform bool u_is_object;
layout(location = 0) out vec4 o_normal;
layout(location = 1) out vec4 o_nocs;
void main() {
  vec3 n = normalize(v_nrm_C);
  if (dot(n, v_pos_C) > 0.0) n = -n;  // the side the camera sees
  o_normal = vec4(n * 0.5 + 0.5, 1.0);
  o_nocs = u_is_object ? vec4(clamp(v_nocs, 0.0, 1.0), 1.0) : vec4(0.0);
}
)";

}  // namespace simip::sim::shaders
