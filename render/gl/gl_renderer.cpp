// The GL 4.5 backend of Renderer, on an EGL or OSMesa context (gl_context.h). Per frame:
//   1. shadow pass: depth of the casters from the sun into a 1024^2 map (when shadows are on;
//      2048^2 cost ~20 ms more per 1080p frame and the 1-tap PCF edges look as good at 1024);
//   2. id pass (only when the caller asked for class ids or depth), single-sampled at pixel
//      centres like the ray tracer's primary rays: class id and view depth. It is then also the
//      depth pre-pass (depth test EQUAL in the colour pass);
//   3. colour pass: lit meshes and the ground, then the sky where nothing was drawn. With
//      quality.supersample >= 2 it renders into a 4x MSAA target instead (own depth, no
//      pre-pass) and is resolved by a blit; llvmpipe's MSAA costs about 4x;
//   4. read back. Top-down orthographic cameras take the exact per-column BEV path instead
//      (render/bev.h, shared with Embree) unless quality.fast_bev is off. Camera passes use an
//      upper-left clip origin, so GL's rows come out top row first and nothing is flipped.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "render/backend_factories.h"
#include "render/bev.h"
#include "render/gl/clip_culling.h"
#include "render/gl/gl_context.h"
#include "render/gl/gl_functions.h"
#include "render/gl/gl_geometry.h"
#include "render/gl/gl_objects.h"
#include "render/gl/gl_targets.h"
#include "render/gl/shader_library.h"
#include "render/gl/sun_camera.h"
#include "render/scene_geometry.h"
#include "render/shading.h"
#include "scenes/error.h"

namespace occ {
namespace gl {
namespace {

constexpr int kShadowMapSize = 1024;
constexpr int kMsaaSamples = 4;
// Surfaces map into window depth [0, kSurfaceDepthMax]; the sky sits at 1 behind all of them,
// even the depth-clamped ground at the horizon.
constexpr double kSurfaceDepthMax = 1.0 - 1.0 / 4096.0;
// Half size of the ground quad: its edge lies below the horizon by less than a pixel at camera
// heights of tens of metres (and haze makes it the horizon colour). Not larger: at 1e5 m,
// with depth clamping (no near/far clipping), llvmpipe's interpolated ground depth came out in
// front of the floor voxels under the overview camera (class-id agreement 0.66).
constexpr float kGroundHalfSize = 1.0e4f;

void set(const GlFunctions& gl, GLuint p, const char* name, int v) {
  gl.ProgramUniform1i(p, gl.GetUniformLocation(p, name), v);
}
void set(const GlFunctions& gl, GLuint p, const char* name, float v) {
  gl.ProgramUniform1f(p, gl.GetUniformLocation(p, name), v);
}
void set(const GlFunctions& gl, GLuint p, const char* name, const Eigen::Vector3f& v) {
  gl.ProgramUniform3f(p, gl.GetUniformLocation(p, name), v.x(), v.y(), v.z());
}
void set(const GlFunctions& gl, GLuint p, const char* name, const Eigen::Matrix4f& m) {
  // Eigen is column-major like GL.
  gl.ProgramUniformMatrix4fv(p, gl.GetUniformLocation(p, name), 1, GL_FALSE, m.data());
}

Eigen::Vector3f srgb_unit(Rgb c) {
  return Eigen::Vector3f(c.r, c.g, c.b) / 255.0f;
}

// Straight alpha from the premultiplied colour an MSAA resolve over a transparent background
// leaves at silhouette edges.
void unpremultiply(ImageRGBA& image) {
  for (size_t n = 0; n < image.pixels.size(); n += 4) {
    uint8_t* p = &image.pixels[n];
    const int a = p[3];
    if (a == 0 || a == 255) continue;
    for (int c = 0; c < 3; ++c) p[c] = uint8_t(std::min(255, (p[c] * 255 + a / 2) / a));
  }
}

// The screen region where the background can show, as a convex polygon in NDC (at most 5
// vertices, counter-clockwise; 0 = none). A full-screen pass costs llvmpipe ~9 ms of CPU at
// 1080p even where every block fails the depth test, so below the horizon, where the ground
// quad covers every pixel, the sky is not drawn at all. The pixel ray's unnormalised direction
// (far-plane point minus near-plane point) is linear in NDC for a perspective camera, so "the
// ray may miss the ground" is a half-plane.
int background_polygon(const Camera& camera, const Eigen::Matrix4f& inverse_view_projection,
                       bool ground_plane, float floor_z, float out[10]) {
  std::vector<Eigen::Vector2d> poly = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
  const double height = double(camera.eye.z()) - floor_z;
  if (ground_plane && camera.projection == ProjectionKind::Perspective && height > 0) {
    const Eigen::Matrix4d inv = inverse_view_projection.cast<double>();
    auto ray = [&](double x, double y) {
      const Eigen::Vector4d n = inv * Eigen::Vector4d(x, y, -1, 1);
      const Eigen::Vector4d f = inv * Eigen::Vector4d(x, y, 1, 1);
      return Eigen::Vector3d(f.head<3>() / f.w() - n.head<3>() / n.w());
    };
    const Eigen::Vector3d r0 = ray(0, 0);
    const double a = r0.z(), b = ray(1, 0).z() - a, c = ray(0, 1).z() - a;
    double longest = 0;
    for (const Eigen::Vector2d& q : poly) longest = std::max(longest, ray(q.x(), q.y()).norm());
    // A ray misses the ground quad only if it meets the plane beyond kGroundHalfSize, i.e.
    // r.z > -height / kGroundHalfSize * |r.xy| >= -height / kGroundHalfSize * longest; and
    // four pixels of slack against rasterisation and rounding.
    const double slack = height / kGroundHalfSize * longest +
                         (std::abs(b) * 8.0 / camera.width + std::abs(c) * 8.0 / camera.height);
    auto side = [&](const Eigen::Vector2d& q) { return a + b * q.x() + c * q.y() + slack; };
    // Sutherland-Hodgman against side >= 0.
    std::vector<Eigen::Vector2d> clipped;
    for (size_t i = 0; i < poly.size(); ++i) {
      const Eigen::Vector2d &p = poly[i], &q = poly[(i + 1) % poly.size()];
      const double sp = side(p), sq = side(q);
      if (sp >= 0) clipped.push_back(p);
      if ((sp >= 0) != (sq >= 0)) clipped.push_back(p + (q - p) * (sp / (sp - sq)));
    }
    poly = std::move(clipped);
  }
  for (size_t i = 0; i < poly.size(); ++i) {
    out[2 * i] = float(poly[i].x());
    out[2 * i + 1] = float(poly[i].y());
  }
  return int(poly.size());
}

// What one frame draws, in index ranges of the uploaded mesh: the camera passes' triangles,
// then the shadow pass's (each culled to its own view, render/gl/clip_culling.h).
struct DrawRanges {
  uint32_t voxels = 0;   // [0, voxels): closed voxel mesh (back faces culled)
  uint32_t casters = 0;  // [voxels, casters): ego and trajectories
  uint32_t ground_first = 0, ground_count = 0;
  std::vector<FaceGroup> voxel_groups;          // [0, voxels) by face direction and pattern
  uint32_t shadow_first = 0, shadow_count = 0;  // the casters the shadow pass rasterises
};

// Replaces mesh.indices by the triangles each pass can see, laid out as DrawRanges says:
// the camera's (voxel groups, curved casters, the ground unculled: it is drawn with depth
// clamping), then the sun's within `shadow_texels` (when there is a sun; `sun_dir` points to it).
DrawRanges cull_to_passes(GlMeshData& mesh, const Eigen::Matrix4f& view_projection,
                          uint32_t ground_first, uint32_t ground_count,
                          const std::optional<SunCamera>& sun, const Eigen::Vector3f& sun_dir,
                          const TexelRect& shadow_texels) {
  DrawRanges ranges;
  std::vector<uint32_t> indices;
  indices.reserve(mesh.indices.size());
  const ClipCuller camera_view(mesh.vertices, view_projection);
  for (FaceGroup group : mesh.voxel_groups) {
    const uint32_t first = uint32_t(indices.size());
    group.count = camera_view.append_visible(mesh.indices, group.first, group.count, indices);
    group.first = first;
    if (group.count > 0) ranges.voxel_groups.push_back(group);
  }
  ranges.voxels = uint32_t(indices.size());
  camera_view.append_visible(mesh.indices, mesh.voxel_indices,
                             mesh.caster_indices - mesh.voxel_indices, indices);
  ranges.casters = uint32_t(indices.size());
  ranges.ground_first = ranges.casters;
  ranges.ground_count = ground_count;
  indices.insert(indices.end(), mesh.indices.begin() + ground_first,
                 mesh.indices.begin() + ground_first + ground_count);
  ranges.shadow_first = uint32_t(indices.size());
  if (sun && !shadow_texels.empty()) {
    // The scissor's rectangle in the map's NDC, a texel wider on each side.
    const float to_ndc = 2.0f / float(kShadowMapSize);
    ClipBox box;
    box.x0 = float(shadow_texels.x0 - 1) * to_ndc - 1;
    box.x1 = float(shadow_texels.x1 + 1) * to_ndc - 1;
    box.y0 = float(shadow_texels.y0 - 1) * to_ndc - 1;
    box.y1 = float(shadow_texels.y1 + 1) * to_ndc - 1;
    const ClipCuller sun_view(mesh.vertices, sun->view_projection, box);
    // Voxel faces turned away from the sun are left out: along a ray from the sun the closed
    // voxel mesh is always entered through a face that looks at the sun, so the nearest depth
    // the map keeps comes from those (the open curved meshes cast with both sides).
    for (const FaceGroup& group : mesh.voxel_groups)
      if (!group.axis_aligned || group.normal.dot(sun_dir) > 0.0f)
        sun_view.append_visible(mesh.indices, group.first, group.count, indices);
    sun_view.append_visible(mesh.indices, mesh.voxel_indices,
                            mesh.caster_indices - mesh.voxel_indices, indices);
    ranges.shadow_count = uint32_t(indices.size()) - ranges.shadow_first;
  }
  mesh.indices = std::move(indices);
  return ranges;
}

// One compiled form of the lit shader (the switches of lit_fs.glsl).
struct LitVariant {
  bool face_plane = true;
  int shadow_taps = 0;  // 0, 1 or 4
  bool haze = false, edges = false, stripes = false;

  int key() const {
    return (face_plane ? 1 : 0) |
           (shadow_taps == 1   ? 2
            : shadow_taps == 4 ? 4
                               : 0) |
           (haze ? 8 : 0) | (edges ? 16 : 0) | (stripes ? 32 : 0);
  }
  std::string defines() const {
    auto line = [](const char* name, int v) {
      return "#define " + std::string(name) + " " + std::to_string(v) + "\n";
    };
    return line("FACE_PLANE", face_plane) + line("SHADOW_TAPS", shadow_taps) + line("HAZE", haze) +
           line("EDGES", edges) + line("STRIPES", stripes);
  }
};

// The lit programs' uniforms of one frame, applied to each program the first time a frame
// uses it.
struct LitUniforms {
  Eigen::Matrix4f view_projection, light_matrix = Eigen::Matrix4f::Identity();
  Eigen::Vector3f eye, grid_origin;
  LightRig rig;
  float shadow_texel = 0, shadow_normal_offset = 0, pixel_angle = 0, voxel_size = 1;
  int orthographic = 0;
  float albedo2[kNumDisplayLabels * 3] = {};
};

class GlRenderer final : public Renderer {
 public:
  explicit GlRenderer(GlContextKind context)
      : context_(create_gl_context(context)),
        gl_(*context_),
        mesh_(gl_),
        shadow_map_(gl_, kShadowMapSize) {
    // The lit programs are built on first use; these two now, so that a broken shader file
    // fails here, with its name, instead of in the middle of a frame.
    lit_program({true, 1, true, true, false});
    lit_program({false, 1, true, false, false});
    sky_ = build_program(gl_,
                         {{"sky_vs.glsl"}, {"lighting.glsl", "sky_fs.glsl"}, "#define SOLID 0\n"});
    solid_background_ = build_program(
        gl_, {{"sky_vs.glsl"}, {"lighting.glsl", "sky_fs.glsl"}, "#define SOLID 1\n"});
    id_ = build_program(gl_, {{"id_vs.glsl"}, {"id_fs.glsl"}});
    shadow_ = build_program(gl_, {{"shadow_vs.glsl"}, {"shadow_fs.glsl"}});
    // The sky triangle comes from gl_VertexID; core GL still needs a bound vertex array.
    empty_vertex_array_ = make_vertex_array(gl_);
    gl_.check("creating the GL renderer");
    const char* threads = std::getenv("LP_NUM_THREADS");  // set by create_gl_context()
    description_ = "gl: " + context_->description() +
                   ", LP_NUM_THREADS=" + (threads ? threads : "default") + ", shaders " +
                   shader_source_location();
  }

  // GL names belong to their context: bind ours before the members delete theirs, in case
  // another renderer's context is current on this thread.
  ~GlRenderer() override { context_->make_current(); }
  GlRenderer(const GlRenderer&) = delete;
  GlRenderer& operator=(const GlRenderer&) = delete;

  Backend backend() const override { return Backend::GL; }
  std::string description() const override { return description_; }

  using Renderer::render;
  RenderOutput render(const PreparedScene& prepared, const Camera& camera) override {
    const auto start = std::chrono::steady_clock::now();
    camera.validate();
    const RenderScene& scene = prepared.scene;
    const bool bev = scene.quality.fast_bev && is_top_down(camera);
    std::optional<SceneGeometry> own_geometry;
    if (!bev && !prepared.voxel_mesh) own_geometry = build_scene_geometry(scene);
    const SceneGeometry& geometry = own_geometry ? *own_geometry : prepared.geometry;
    if (bev) {
      // The exact per-column path both backends share (render/bev.h): same pixels, no GL.
      RenderOutput out = render_bev(scene, geometry, camera);
      out.milliseconds =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
              .count();
      return out;
    }
    GlMeshData mesh_data = scene_mesh_data(geometry);
    uint32_t ground_first = 0, ground_count = 0;
    if (scene.background.ground_plane) {
      ground_first = uint32_t(mesh_data.indices.size());
      append_ground(mesh_data, geometry.floor_z, camera.eye.head<2>(), kGroundHalfSize,
                    srgb_to_linear(scene.background.ground_color));
      ground_count = uint32_t(mesh_data.indices.size()) - ground_first;
    }

    const Eigen::Matrix4f view_projection = camera.view_projection();
    const LightRig rig = make_light_rig(scene.light);
    std::optional<SunCamera> sun;
    TexelRect shadow_texels;
    if (scene.light.shadows && mesh_data.caster_indices > 0) {
      // The map covers the casters and the grid's floor (which receives their shadows).
      Eigen::AlignedBox3f bounds = mesh_data.bounds;
      bounds.extend(scene.grid.spec.origin);
      bounds.extend(scene.grid.spec.max_corner());
      sun = fit_sun_camera(rig.sun_dir, bounds, kShadowMapSize);
      // Look-ups reach 1.5 texels (4 taps) + 1 (bilinear) + the normal offset (1.5) around the
      // point: 5 texels of margin.
      shadow_texels = visible_shadow_texels(*sun, view_projection, kShadowMapSize, 5);
    }
    const DrawRanges ranges = cull_to_passes(mesh_data, view_projection, ground_first, ground_count,
                                             sun, rig.sun_dir, shadow_texels);

    context_->make_current();
    mesh_.upload(mesh_data);
    const int samples = scene.quality.supersample >= 2 ? kMsaaSamples : 1;
    if (!targets_ || targets_->width() != camera.width || targets_->height() != camera.height ||
        targets_->samples() != samples)
      targets_ = std::make_unique<FrameTargets>(gl_, camera.width, camera.height, samples);
    if (sun) shadow_pass(*sun, ranges, shadow_texels);
    // Shadow filter: none, one bilinear PCF tap (the fast path), four (with supersampling).
    shadow_taps_ = !sun ? 0 : samples > 1 ? 4 : 1;
    set_frame_uniforms(scene, camera, geometry, rig, sun);

    // The sky of a camera that draws a second frame (a video, a benchmark, a figure's cells)
    // is kept from then on: pixels nothing covered take it after the read-back, instead of a
    // sky pass (~4.5 ms of llvmpipe per 1080p frame, even where surfaces cover it).
    composite_sky_ = false;
    if (scene.background.kind == BackgroundKind::Sky && samples == 1) {
      const std::vector<float> key = sky_key(camera, rig.sun_dir);
      if (key != sky_key_) {
        sky_key_ = key;
        sky_image_ = ImageRGBA();
      } else if (sky_image_.pixels.empty()) {
        render_sky_image(camera);
      }
      composite_sky_ = !sky_image_.pixels.empty() && background_vertices_ > 0;
    }

    const bool want_ids = scene.outputs.class_id || scene.outputs.depth;
    if (samples == 1 && want_ids) {
      id_pass(camera, ranges, true);
      color_pass(scene, camera, ranges, targets_->color_fbo(), /*after_prepass=*/true);
    } else if (samples == 1) {
      // Colour only (occ render, occ video): no second raster of every triangle; these frames
      // have little overdraw, so the pre-pass saved less than it cost.
      color_pass(scene, camera, ranges, targets_->color_fbo(), /*after_prepass=*/false);
    } else {
      if (want_ids) id_pass(camera, ranges, true);
      color_pass(scene, camera, ranges, targets_->msaa_fbo(), /*after_prepass=*/false);
      gl_.BlitNamedFramebuffer(targets_->msaa_fbo(), targets_->color_fbo(), 0, 0, camera.width,
                               camera.height, 0, 0, camera.width, camera.height,
                               GL_COLOR_BUFFER_BIT, GL_NEAREST);
    }

    RenderOutput out;
    read_back(scene, camera, out);
    gl_.check("rendering a frame");
    if (composite_sky_) fill_uncovered(out.color, sky_image_, background_rows_);
    if (scene.background.kind == BackgroundKind::Transparent && samples > 1)
      unpremultiply(out.color);
    out.milliseconds =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    return out;
  }

 private:
  // Draws the casters into the map, within `visible` only (a scissor; the rest keeps the cleared
  // depth 1, i.e. lit, and no pixel of the camera looks it up).
  void shadow_pass(const SunCamera& sun, const DrawRanges& ranges, const TexelRect& visible) {
    gl_.ClipControl(GL_LOWER_LEFT, GL_NEGATIVE_ONE_TO_ONE);  // the map is sampled bottom-up
    gl_.BindFramebuffer(GL_FRAMEBUFFER, shadow_map_.fbo());
    gl_.Viewport(0, 0, kShadowMapSize, kShadowMapSize);
    gl_.Enable(GL_DEPTH_TEST);
    gl_.DepthFunc(GL_LESS);
    gl_.DepthMask(GL_TRUE);
    gl_.DepthRange(0.0, 1.0);
    gl_.ColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
    const float one = 1.0f;
    gl_.ClearBufferfv(GL_DEPTH, 0, &one);
    if (visible.empty()) {
      gl_.ColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
      return;
    }
    gl_.Enable(GL_SCISSOR_TEST);
    gl_.Scissor(visible.x0, visible.y0, visible.x1 - visible.x0, visible.y1 - visible.y0);
    gl_.Disable(GL_CULL_FACE);  // both sides cast: thin and open meshes too
    // Slope-scaled bias against acne on faces lit at grazing angles.
    gl_.Enable(GL_POLYGON_OFFSET_FILL);
    gl_.PolygonOffset(1.5f, 4.0f);
    gl_.UseProgram(shadow_.id());
    set(gl_, shadow_.id(), "u_light_view_projection", sun.view_projection);
    mesh_.draw(ranges.shadow_first, ranges.shadow_count);
    gl_.Disable(GL_SCISSOR_TEST);
    gl_.Disable(GL_POLYGON_OFFSET_FILL);
    gl_.ColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  }

  void set_frame_uniforms(const RenderScene& scene, const Camera& camera,
                          const SceneGeometry& geometry, const LightRig& rig,
                          const std::optional<SunCamera>& sun) {
    ++frame_;
    const Eigen::Matrix4f view_projection = camera.view_projection();
    // The inverse in double: far/near ratios of 10^4 lose the ray direction in float.
    const Eigen::Matrix4f inverse_view_projection =
        view_projection.cast<double>().inverse().cast<float>();
    const bool ortho = camera.projection == ProjectionKind::Orthographic;
    set(gl_, id_.id(), "u_view_projection", view_projection);
    set(gl_, id_.id(), "u_eye", camera.eye);
    set(gl_, id_.id(), "u_forward", camera.forward());

    LitUniforms& u = lit_uniforms_;
    u.view_projection = view_projection;
    u.eye = camera.eye;
    u.rig = rig;
    if (sun) {
      u.light_matrix = sun->shadow_matrix;
      u.shadow_texel = 1.0f / float(kShadowMapSize);
      u.shadow_normal_offset = 1.5f * sun->texel_metres;
    }
    u.orthographic = ortho ? 1 : 0;
    haze_ = scene.background.kind == BackgroundKind::Sky && !ortho;
    voxel_edges_ = scene.quality.voxel_edges;
    const float tan_y = std::tan(0.5f * camera.fov_y_deg * 3.14159265358979f / 180.0f);
    u.pixel_angle =
        ortho ? camera.ortho_height / float(camera.height) : 2.0f * tan_y / float(camera.height);
    u.grid_origin = scene.grid.spec.origin;
    u.voxel_size = scene.grid.spec.voxel_size;
    for (int m = 0; m < kNumDisplayLabels; ++m)
      for (int c = 0; c < 3; ++c) u.albedo2[3 * m + c] = geometry.materials[m].albedo2[c];

    const GLuint sky = sky_.id();
    set(gl_, sky, "u_sun_dir", rig.sun_dir);
    set(gl_, sky, "u_inverse_view_projection", inverse_view_projection);
    set(gl_, solid_background_.id(), "u_inverse_view_projection", inverse_view_projection);
    float polygon[10] = {};
    background_vertices_ = background_polygon(
        camera, inverse_view_projection, scene.background.ground_plane, geometry.floor_z, polygon);
    for (GLuint p : {sky, solid_background_.id()})
      gl_.ProgramUniform2fv(p, gl_.GetUniformLocation(p, "u_polygon"), 5, polygon);
    // The image rows the background polygon touches (NDC y up, image rows top first), +1 row.
    background_rows_ = {0, 0};
    if (background_vertices_ > 0) {
      float lo = 1, hi = -1;
      for (int v = 0; v < background_vertices_; ++v) {
        lo = std::min(lo, polygon[2 * v + 1]);
        hi = std::max(hi, polygon[2 * v + 1]);
      }
      const float h = float(camera.height);
      background_rows_ = {std::clamp(int(std::floor(0.5f * (1 - hi) * h)) - 1, 0, camera.height),
                          std::clamp(int(std::ceil(0.5f * (1 - lo) * h)) + 1, 0, camera.height)};
    }
    set(gl_, solid_background_.id(), "u_background_srgb", srgb_unit(scene.background.color));
  }

  // The program for `variant`, compiled the first time it is asked for.
  Program& lit_program(const LitVariant& variant) {
    auto it = lit_programs_.find(variant.key());
    if (it == lit_programs_.end()) {
      Program program = build_program(
          gl_,
          {{"lighting.glsl", "lit_vs.glsl"}, {"lighting.glsl", "lit_fs.glsl"}, variant.defines()});
      set(gl_, program.id(), "u_shadow_map", 0);
      it = lit_programs_.emplace(variant.key(), LitProgram{std::move(program), 0}).first;
    }
    return it->second.program;
  }

  // Binds the lit program for `variant`, with this frame's uniforms.
  void use_lit(const LitVariant& variant) {
    const GLuint p = lit_program(variant).id();
    LitProgram& lit = lit_programs_.at(variant.key());
    if (lit.frame != frame_) {
      lit.frame = frame_;
      const LitUniforms& u = lit_uniforms_;
      set(gl_, p, "u_view_projection", u.view_projection);
      set(gl_, p, "u_eye", u.eye);
      set(gl_, p, "u_sun_dir", u.rig.sun_dir);
      set(gl_, p, "u_sun_color", u.rig.sun_color);
      set(gl_, p, "u_sky_color", u.rig.sky_color);
      set(gl_, p, "u_bounce_color", u.rig.bounce_color);
      set(gl_, p, "u_light_matrix", u.light_matrix);
      set(gl_, p, "u_shadow_texel", u.shadow_texel);
      set(gl_, p, "u_shadow_normal_offset", u.shadow_normal_offset);
      set(gl_, p, "u_orthographic", u.orthographic);
      set(gl_, p, "u_pixel_angle", u.pixel_angle);
      set(gl_, p, "u_grid_origin", u.grid_origin);
      set(gl_, p, "u_voxel_size", u.voxel_size);
      gl_.ProgramUniform3fv(p, gl_.GetUniformLocation(p, "u_albedo2"), kNumDisplayLabels,
                            u.albedo2);
    }
    gl_.UseProgram(p);
  }

  // Camera passes: the upper-left origin puts the image's top row at GL row 0. GL evaluates
  // facing in the flipped window space too, so counter-clockwise faces stay front faces.
  void begin_camera_pass(GLuint fbo, const Camera& camera) {
    gl_.ClipControl(GL_UPPER_LEFT, GL_NEGATIVE_ONE_TO_ONE);
    gl_.BindFramebuffer(GL_FRAMEBUFFER, fbo);
    gl_.Viewport(0, 0, camera.width, camera.height);
    gl_.Enable(GL_DEPTH_TEST);
    gl_.DepthRange(0.0, kSurfaceDepthMax);
    gl_.FrontFace(GL_CCW);
    gl_.CullFace(GL_BACK);
  }

  // Voxels with back faces culled (a closed mesh), the rest two-sided, then the ground with
  // depth clamping so the far plane does not cut it off before the horizon.
  void draw_surfaces(const DrawRanges& ranges) {
    gl_.Enable(GL_CULL_FACE);
    mesh_.draw(0, ranges.voxels);
    gl_.Disable(GL_CULL_FACE);
    mesh_.draw(ranges.voxels, ranges.casters - ranges.voxels);
    if (ranges.ground_count > 0) {
      gl_.Enable(GL_DEPTH_CLAMP);
      mesh_.draw(ranges.ground_first, ranges.ground_count);
      gl_.Disable(GL_DEPTH_CLAMP);
    }
  }

  // The colour pass's surfaces: each voxel face group with the program it needs (no shadow
  // look-up on faces turned away from the sun: n.l = 0 there already), then the curved casters
  // and the ground.
  void draw_lit_surfaces(const DrawRanges& ranges) {
    gl_.Enable(GL_CULL_FACE);
    for (const FaceGroup& group : ranges.voxel_groups) {
      LitVariant v;
      v.face_plane = group.axis_aligned;
      v.shadow_taps = group.axis_aligned && group.normal.dot(lit_uniforms_.rig.sun_dir) <= 0.0f
                          ? 0
                          : shadow_taps_;
      v.haze = haze_;
      v.edges = group.axis_aligned && group.edges && voxel_edges_;
      v.stripes = group.axis_aligned && group.stripes;
      use_lit(v);
      mesh_.draw(group.first, group.count);
    }
    gl_.Disable(GL_CULL_FACE);
    if (ranges.casters > ranges.voxels) {
      use_lit({false, shadow_taps_, haze_, false, false});
      mesh_.draw(ranges.voxels, ranges.casters - ranges.voxels);
    }
    if (ranges.ground_count > 0) {
      use_lit({true, shadow_taps_, haze_, false, false});
      gl_.Enable(GL_DEPTH_CLAMP);
      mesh_.draw(ranges.ground_first, ranges.ground_count);
      gl_.Disable(GL_DEPTH_CLAMP);
    }
  }

  void id_pass(const Camera& camera, const DrawRanges& ranges, bool write_ids) {
    begin_camera_pass(targets_->id_fbo(), camera);
    gl_.DepthFunc(GL_LESS);
    gl_.DepthMask(GL_TRUE);
    const float one = 1.0f;
    gl_.ClearBufferfv(GL_DEPTH, 0, &one);
    if (write_ids) {
      const GLuint background[4] = {kPixelBackground, 0, 0, 0};
      const float infinite[4] = {std::numeric_limits<float>::infinity(), 0, 0, 0};
      gl_.ClearBufferuiv(GL_COLOR, 0, background);
      gl_.ClearBufferfv(GL_COLOR, 1, infinite);
    } else {
      gl_.ColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);  // a depth-only pre-pass
    }
    gl_.UseProgram(id_.id());
    draw_surfaces(ranges);
    gl_.ColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  }

  void color_pass(const RenderScene& scene, const Camera& camera, const DrawRanges& ranges,
                  GLuint fbo, bool after_prepass) {
    begin_camera_pass(fbo, camera);
    if (after_prepass) {
      gl_.DepthFunc(GL_EQUAL);  // the pre-pass's depth: one lit fragment per pixel
      gl_.DepthMask(GL_FALSE);
    } else {
      gl_.DepthFunc(GL_LESS);
      gl_.DepthMask(GL_TRUE);
      const float one = 1.0f;
      gl_.ClearBufferfv(GL_DEPTH, 0, &one);
    }
    const float transparent[4] = {0, 0, 0, 0};
    if (scene.background.kind == BackgroundKind::Transparent || composite_sky_)
      gl_.ClearBufferfv(GL_COLOR, 0, transparent);
    gl_.BindTextureUnit(0, shadow_map_.texture());
    draw_lit_surfaces(ranges);
    if (scene.background.kind != BackgroundKind::Transparent && !composite_sky_ &&
        background_vertices_ > 0) {
      // The sky at depth 1 (clamped), behind every surface: only uncovered pixels pass.
      gl_.DepthFunc(GL_LEQUAL);
      gl_.DepthMask(GL_FALSE);
      gl_.DepthRange(0.0, 1.0);
      gl_.Enable(GL_DEPTH_CLAMP);
      gl_.UseProgram(scene.background.kind == BackgroundKind::Solid ? solid_background_.id()
                                                                    : sky_.id());
      gl_.BindVertexArray(empty_vertex_array_.id());
      gl_.DrawArrays(GL_TRIANGLE_FAN, 0, background_vertices_);
      gl_.Disable(GL_DEPTH_CLAMP);
    }
    gl_.DepthMask(GL_TRUE);
  }

  // What the sky depends on: the camera's pose, projection and size, and the sun.
  static std::vector<float> sky_key(const Camera& c, const Eigen::Vector3f& sun_dir) {
    std::vector<float> key = {float(c.projection == ProjectionKind::Orthographic),
                              c.fov_y_deg,
                              c.ortho_height,
                              float(c.width),
                              float(c.height),
                              c.near_clip,
                              c.far_clip};
    for (const Eigen::Vector3f* v : {&c.eye, &c.target, &c.up, &sun_dir})
      key.insert(key.end(), v->data(), v->data() + 3);
    return key;
  }

  // The sky pass alone over the whole screen (the frame's uniforms are set), read back.
  void render_sky_image(const Camera& camera) {
    begin_camera_pass(targets_->color_fbo(), camera);
    gl_.Disable(GL_DEPTH_TEST);
    const float screen[10] = {-1, -1, 1, -1, 1, 1, -1, 1, 0, 0};
    gl_.ProgramUniform2fv(sky_.id(), gl_.GetUniformLocation(sky_.id(), "u_polygon"), 5, screen);
    gl_.UseProgram(sky_.id());
    gl_.BindVertexArray(empty_vertex_array_.id());
    gl_.DrawArrays(GL_TRIANGLE_FAN, 0, 4);
    gl_.Enable(GL_DEPTH_TEST);
    sky_image_ = ImageRGBA(camera.width, camera.height);
    gl_.PixelStorei(GL_PACK_ALIGNMENT, 1);
    gl_.BindFramebuffer(GL_READ_FRAMEBUFFER, targets_->color_fbo());
    gl_.ReadBuffer(GL_COLOR_ATTACHMENT0);
    gl_.ReadPixels(0, 0, camera.width, camera.height, GL_RGBA, GL_UNSIGNED_BYTE,
                   sky_image_.pixels.data());
    gl_.check("drawing the sky");
  }

  // Pixels of `rows` nothing was drawn on (alpha 0 after the transparent clear) take the sky's.
  static void fill_uncovered(ImageRGBA& color, const ImageRGBA& sky, std::pair<int, int> rows) {
    static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "alpha is the top byte of a word");
    constexpr uint32_t kAlpha = 0xFF000000u;
    const size_t first = size_t(rows.first) * size_t(color.width);
    const size_t n = size_t(rows.second - rows.first) * size_t(color.width);
    uint8_t* c = color.pixels.data() + 4 * first;
    const uint8_t* k = sky.pixels.data() + 4 * first;
    for (size_t i = 0; i < n; ++i) {  // whole words: a select the compiler vectorises
      uint32_t drawn, background;
      std::memcpy(&drawn, c + 4 * i, 4);
      std::memcpy(&background, k + 4 * i, 4);
      drawn = (drawn & kAlpha) ? drawn : background;
      std::memcpy(c + 4 * i, &drawn, 4);
    }
  }

  void read_back(const RenderScene& scene, const Camera& camera, RenderOutput& out) {
    const int w = camera.width, h = camera.height;
    gl_.PixelStorei(GL_PACK_ALIGNMENT, 1);
    out.color = ImageRGBA(w, h);
    gl_.BindFramebuffer(GL_READ_FRAMEBUFFER, targets_->color_fbo());
    gl_.ReadBuffer(GL_COLOR_ATTACHMENT0);
    gl_.ReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, out.color.pixels.data());
    gl_.BindFramebuffer(GL_READ_FRAMEBUFFER, targets_->id_fbo());
    if (scene.outputs.class_id) {
      out.class_id = Buffer2D<uint8_t>(w, h);
      gl_.ReadBuffer(GL_COLOR_ATTACHMENT0);
      gl_.ReadPixels(0, 0, w, h, GL_RED_INTEGER, GL_UNSIGNED_BYTE, out.class_id.values.data());
    }
    if (scene.outputs.depth) {
      out.depth = Buffer2D<float>(w, h);
      gl_.ReadBuffer(GL_COLOR_ATTACHMENT1);
      gl_.ReadPixels(0, 0, w, h, GL_RED, GL_FLOAT, out.depth.values.data());
    }
  }

  std::unique_ptr<GlContext> context_;
  GlFunctions gl_;
  GpuMesh mesh_;
  ShadowMap shadow_map_;
  std::unique_ptr<FrameTargets> targets_;
  struct LitProgram {
    Program program;
    uint64_t frame = 0;  // the last frame whose uniforms it holds
  };
  std::map<int, LitProgram> lit_programs_;
  LitUniforms lit_uniforms_;
  uint64_t frame_ = 0;
  int shadow_taps_ = 0;
  int background_vertices_ = 0;
  std::pair<int, int> background_rows_{0, 0};  // [first, last) image rows it may cover
  std::vector<float> sky_key_;                 // the camera and sun of the last frame with a sky
  ImageRGBA sky_image_;                        // their sky, once a second frame used them
  bool composite_sky_ = false;                 // this frame takes its sky from sky_image_
  bool haze_ = false, voxel_edges_ = false;
  Program sky_, solid_background_, id_, shadow_;
  VertexArray empty_vertex_array_;
  std::string description_;
};

}  // namespace
}  // namespace gl

std::unique_ptr<Renderer> create_gl_renderer(GlContextKind context) {
  try {
    return std::make_unique<gl::GlRenderer>(context);
  } catch (const Error& e) {
    throw Error("renderer", std::string("the gl backend failed to start: ") + e.what());
  }
}

}  // namespace occ
