// The renderer interface both backends implement. Create a renderer once and render many frames
// with it (the GL backend keeps its context, Embree its device and thread pool).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "render/camera.h"
#include "render/render_scene.h"
#include "scenes/image.h"

namespace occ {

enum class Backend { Embree, GL };
std::string_view backend_name(Backend b);  // "embree", "gl"
std::optional<Backend> parse_backend(std::string_view name);

// Which OpenGL context the GL backend draws with (`--gl`): EGL (Mesa's surfaceless platform, or a
// GPU through EGL's device platform), OSMesa (llvmpipe; gone from Mesa 25), or Auto: EGL when it
// initialises, else OSMesa. The Embree backend ignores it.
enum class GlContextKind { Auto, Egl, OSMesa };
std::string_view gl_context_name(GlContextKind kind);  // "auto", "egl", "osmesa"
std::optional<GlContextKind> parse_gl_context(std::string_view name);

struct RendererOptions {
  GlContextKind gl_context = GlContextKind::Auto;
};

// Values of RenderOutput::class_id besides the voxel classes 0..16.
constexpr uint8_t kPixelWrongClass = 18;     // diff: occupied in both, classes differ
constexpr uint8_t kPixelFalsePositive = 19;  // diff: forecast occupied, truth free
constexpr uint8_t kPixelFalseNegative = 20;  // diff: truth occupied, forecast free
constexpr uint8_t kPixelGround = 252;        // the ground plane under the grid
constexpr uint8_t kPixelTrajectory = 253;    // trajectory tubes and waypoint markers
constexpr uint8_t kPixelEgo = 254;           // the ego vehicle
constexpr uint8_t kPixelBackground = 255;    // sky / background

struct RenderOutput {
  ImageRGBA color;             // width x height, top row first, straight (non-premultiplied) alpha
  Buffer2D<float> depth;       // view-space depth in metres (along the camera's forward axis,
                               // orthographic: from the image plane); +inf for background.
                               // Empty when scene.outputs.depth is false.
  Buffer2D<uint8_t> class_id;  // what each pixel centre sees (classes, kPixel* values);
                               // empty when scene.outputs.class_id is false.
  double milliseconds = 0;     // wall time of render(), for progress lines and benchmarks
};

// A scene with the CPU half of a frame done: validated, the voxel labels chosen (diff and mask
// modes), the greedy voxel mesh, materials, ego and trajectory geometry built. Defined in
// render/scene_geometry.h; backends only read it.
struct PreparedScene;

// Builds a PreparedScene for drawing with `camera` (a top-down camera on the exact BEV path needs
// no mesh). Needs no renderer and runs on any thread, so a caller can prepare the next frame while
// a renderer draws this one (occ video does). Throws occ::Error for an invalid scene.
std::shared_ptr<const PreparedScene> prepare_scene(RenderScene scene, const Camera& camera);

class Renderer {
 public:
  virtual ~Renderer() = default;
  // Throws occ::Error for an invalid scene or camera (see their validate()).
  RenderOutput render(const RenderScene& scene, const Camera& camera);
  // The same for a prepared scene (any camera: a mesh the camera needs is built if missing).
  // RenderOutput::milliseconds then counts the drawing only.
  virtual RenderOutput render(const PreparedScene& prepared, const Camera& camera) = 0;
  virtual Backend backend() const = 0;
  // One line for logs: backend, device, threads ("embree 3.13.5, 2 threads, avx512").
  virtual std::string description() const = 0;
};

// Throws occ::Error("renderer", ...) when the backend is not built in or fails to start. The GL
// backend's description() names the context it got (for Auto: which one, and why).
std::unique_ptr<Renderer> create_renderer(Backend backend, const RendererOptions& options = {});
bool backend_available(Backend backend);

}  // namespace occ
