// `clothloop render`: one depth (and optionally colour, mask, point cloud) image of a saved
// cloth state on the table, with the camera YAML beside the depth image (docs/rendering.md).
#include <spdlog/spdlog.h>

#include <chrono>
#include <memory>

#include "app/commands.h"
#include "app/common_options.h"
#include "app/depth_camera.h"
#include "app/scene_camera.h"
#include "clothloop/core/camera.h"
#include "clothloop/core/depth_image.h"
#include "clothloop/core/errors.h"
#include "clothloop/core/files.h"
#include "clothloop/render/depth_output.h"
#include "clothloop/render/renderer.h"
#include "clothloop/render/sensor_noise.h"

namespace clothloop::app {
namespace {

struct RenderOptions {
  std::string scene_path;
  StateOptions state;
  std::string depth_path, rgb_path, mask_path, cloud_path, camera_path;
  std::string noise;  // empty: camera.noise of the scene
  std::string depth_source;  // empty: camera.depth_source of the scene
  std::uint64_t seed = 0;
  bool has_seed = false;
};

bool is_depth_extension(const std::filesystem::path& path) {
  const std::string ext = path.extension().string();
  return ext == ".png" || ext == ".tif" || ext == ".tiff";
}

void run_render(const RenderOptions& o) {
  refuse_overwriting_inputs({o.scene_path, o.state.path, o.state.constraints, o.camera_path},
                            {o.depth_path, camera_yaml_beside(o.depth_path), o.rgb_path, o.mask_path, o.cloud_path});
  Scene scene = scene_or_default(o.scene_path);
  if (!o.depth_source.empty()) scene.camera.depth_source = parse_choice<DepthSource>(o.depth_source, "--depth-source");
  if (!is_depth_extension(o.depth_path))
    throw InputError("--depth " + o.depth_path + ": depth images are .png (16-bit mm) or .tif/.tiff (float32 m)");
  for (const std::string* image : {&o.rgb_path, &o.mask_path})
    if (!image->empty() && std::filesystem::path(*image).extension() != ".png")
      throw InputError(*image + ": colour and mask images are written as .png");
  const SensorNoise noise = o.noise.empty() ? scene.camera.noise : parse_choice<SensorNoise>(o.noise, "--noise");
  // The camera: a file if given (e.g. the YAML of a real sensor), else the scene's camera
  // `distance` above the table centre looking straight down.
  const Camera camera = o.camera_path.empty() ? scene_camera(scene) : read_camera_yaml(o.camera_path);
  const ClothState state = load_state_option(o.state, scene);

  const auto start = std::chrono::steady_clock::now();
  DepthCamera depth_camera(scene, camera);
  const RenderResult view = depth_camera.observe(state.mesh);
  const cv::Mat1f depth = apply_sensor_noise(view.depth, noise, o.has_seed ? o.seed : scene.sim.seed);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (depth_camera.uses_points()) {
    // The paper's point path against the rasterised mesh, on the same state (issue #7).
    const RenderResult& mesh_view = depth_camera.picture(state.mesh);
    const DepthDifference d = depth_difference(view.depth, mesh_view.depth, view.cloth_mask & mesh_view.cloth_mask);
    spdlog::info("point path vs OSMesa depth over {} cloth pixels: mean {:.3f} mm, p95 {:.3f} mm, max {:.1f} mm",
                 d.pixels, 1000 * d.mean_abs_m, 1000 * d.p95_abs_m, 1000 * d.max_abs_m);
  }

  write_depth_with_camera(o.depth_path, depth, camera);
  spdlog::info("rendered {}x{} ({} noise, {} cloth pixels) in {:.1f} ms; wrote {} and {}", camera.width,
               camera.height, name_of(noise), cv::countNonZero(view.cloth_mask), 1000 * wall, o.depth_path,
               camera_yaml_beside(o.depth_path).string());
  if (!o.rgb_path.empty()) {
    write_image(o.rgb_path, view.rgb);
    spdlog::info("wrote {}", o.rgb_path);
  }
  if (!o.mask_path.empty()) {
    write_image(o.mask_path, view.cloth_mask);
    spdlog::info("wrote {}", o.mask_path);
  }
  if (!o.cloud_path.empty()) {
    const auto points = back_project(depth, camera);
    write_point_cloud_ply(o.cloud_path, points);
    spdlog::info("wrote {} ({} points)", o.cloud_path, points.size());
  }
}

}  // namespace

void add_render_command(CLI::App& app, const GlobalOptions& global) {
  auto* cmd = app.add_subcommand("render", "Render the depth image (and colour, mask, point cloud) of a cloth state");
  auto o = std::make_shared<RenderOptions>();
  add_scene_option(cmd, o->scene_path);
  add_state_options(cmd, o->state, true);
  cmd->add_option("--depth", o->depth_path,
                  "Output depth image: .png (16-bit mm, 0 = none) or .tif (float32 m); the camera YAML is "
                  "written beside it with the extension .yaml")
      ->required();
  cmd->add_option("--rgb", o->rgb_path, "Output colour image (.png)");
  cmd->add_option("--mask", o->mask_path, "Output cloth mask (.png, 255 = cloth)");
  cmd->add_option("--cloud", o->cloud_path, "Output point cloud (.ply, world frame, metres)");
  cmd->add_option("--noise", o->noise, "Sensor model: none or kinect (default: camera.noise of the scene)")
      ->check(choice_of<SensorNoise>());
  cmd->add_option("--depth-source", o->depth_source,
                  "mesh (OSMesa) or points (the paper's point path; also reports its difference from OSMesa); "
                  "default: camera.depth_source of the scene")
      ->check(choice_of<DepthSource>());
  cmd->add_option("--camera", o->camera_path, "Camera YAML (default: the scene's camera looking down)");
  cmd->add_option("--seed", o->seed, "Seed of the sensor noise (default: sim.seed of the scene)")
      ->check(seed_value())
      ->each([o](const std::string&) { o->has_seed = true; });
  cmd->callback([o, &global] {
    configure_logging(global);
    run_render(*o);
  });
}

}  // namespace clothloop::app
