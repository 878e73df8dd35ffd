// Perception benchmarks (Google Benchmark). Targets (docs/performance-perception.md):
// height map + clustering analysis of a 640×480 depth image ≤ 50 ms.
//
// Run: build/bench/perception_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
//
// To add a benchmark: write a function taking benchmark::State& and register it with
// BENCHMARK(...) below the existing ones; the shared inputs come from the fixtures section.

#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <numbers>

#include "clothloop/core/depth_image.h"
#include "clothloop/perception/clustering.h"
#include "clothloop/perception/flatness.h"
#include "clothloop/perception/geometry.h"
#include "clothloop/perception/height_map.h"
#include "clothloop/perception/perceive.h"

namespace {

using namespace clothloop;

// ---- fixtures: depth images shared by the benchmarks -------------------------------------

// The default camera (1 m above the table, 640×480) with `scale` times its pixels a side and
// its focal length: the same view, finer.
Camera scaled_camera(int scale) {
  return Camera::looking_down(1.0, 640 * scale, 480 * scale, 525.0 * scale, 525.0 * scale);
}

// A crumpled-looking synthetic cloth seen by `camera`: a 0.4 m square, 2 mm thick, with a
// dozen wrinkles of 5–20 mm in random directions (fixed pseudo-random numbers), ray cast per
// pixel.
cv::Mat1f synthetic_depth_seen_by(const Camera& camera) {
  struct Ridge { double amplitude, sigma, x, y, angle; };
  std::vector<Ridge> ridges;
  unsigned state = 12345;
  const auto next = [&] { state = state * 1103515245u + 12345u; return double((state >> 8) & 0xffff) / 65535.0; };
  for (int i = 0; i < 12; ++i)
    ridges.push_back({0.005 + 0.015 * next(), 0.004 + 0.008 * next(), -0.15 + 0.3 * next(), -0.15 + 0.3 * next(), std::numbers::pi * next()});
  const auto height = [&](double x, double y) {
    if (std::abs(x) > 0.2 || std::abs(y) > 0.2) return 0.0;
    double h = 0.002;
    for (const Ridge& r : ridges) {
      const double d = -(x - r.x) * std::sin(r.angle) + (y - r.y) * std::cos(r.angle);
      h += r.amplitude * std::exp(-d * d / (2 * r.sigma * r.sigma));
    }
    return h;
  };
  cv::Mat1f out(camera.height, camera.width);
  const Eigen::Vector3d origin = camera.centre();
  for (int v = 0; v < camera.height; ++v)
    for (int u = 0; u < camera.width; ++u) {
      const Eigen::Vector3d ray = camera.point_in_world(u, v, 1.0) - origin;
      double t = -origin.z() / ray.z();
      for (int i = 0; i < 30; ++i) {  // fixed point: z(t) = h(x(t), y(t))
        const Eigen::Vector3d p = origin + t * ray;
        t = (height(p.x(), p.y()) - origin.z()) / ray.z();
      }
      out(v, u) = float(t);
    }
  return out;
}

const Camera& synthetic_camera() {
  static const Camera camera = scaled_camera(1);
  return camera;
}

const cv::Mat1f& synthetic_depth() {
  static const cv::Mat1f depth = synthetic_depth_seen_by(synthetic_camera());
  return depth;
}

// A real Kinect image from the repository's test data (tests/data/real, CloPeMa licence there;
// bench/CMakeLists.txt passes the folder as CLOTHLOOP_TEST_DATA_DIR).
const cv::Mat1f& real_depth() {
  static const cv::Mat1f depth = [] {
    return read_depth_image(std::filesystem::path(CLOTHLOOP_TEST_DATA_DIR) / "real" / "cloD02321.png");
  }();
  return depth;
}

// ---- benchmarks ---------------------------------------------------------------------------

void BM_HeightMapKnownPlane(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(make_height_map(synthetic_depth(), synthetic_camera()));
}
BENCHMARK(BM_HeightMapKnownPlane)->Unit(benchmark::kMillisecond);

void BM_HeightMapRansac(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(make_height_map(real_depth(), Camera::kinect_v1()));
}
BENCHMARK(BM_HeightMapRansac)->Unit(benchmark::kMillisecond);

void BM_ClusteringAnalysis(benchmark::State& state) {
  const HeightMap map = make_height_map(synthetic_depth(), synthetic_camera());
  for (auto _ : state) benchmark::DoNotOptimize(analyse_clustering(map));
}
BENCHMARK(BM_ClusteringAnalysis)->Unit(benchmark::kMillisecond);

// The target: depth image -> height map -> clustering wrinkles, simulation (known plane)...
void BM_HeightMapAndClustering(benchmark::State& state) {
  for (auto _ : state) {
    const HeightMap map = make_height_map(synthetic_depth(), synthetic_camera());
    benchmark::DoNotOptimize(analyse_clustering(map));
  }
}
BENCHMARK(BM_HeightMapAndClustering)->Unit(benchmark::kMillisecond);

// ...and a real Kinect image (RANSAC plane).
void BM_HeightMapAndClusteringReal(benchmark::State& state) {
  for (auto _ : state) {
    const HeightMap map = make_height_map(real_depth(), Camera::kinect_v1());
    benchmark::DoNotOptimize(analyse_clustering(map));
  }
}
BENCHMARK(BM_HeightMapAndClusteringReal)->Unit(benchmark::kMillisecond);

void BM_GlobalWrinkledness(benchmark::State& state) {
  const HeightMap map = make_height_map(synthetic_depth(), synthetic_camera());
  for (auto _ : state) benchmark::DoNotOptimize(global_wrinkledness(map));
}
BENCHMARK(BM_GlobalWrinkledness)->Unit(benchmark::kMillisecond);

void BM_CoverageFromMesh(benchmark::State& state) {
  ClothMesh mesh;
  mesh.rows = mesh.cols = 40;
  for (int r = 0; r < 40; ++r)
    for (int c = 0; c < 40; ++c) mesh.positions.emplace_back(-0.25 + 0.5 * c / 39, -0.25 + 0.5 * r / 39, 0.001);
  mesh.faces = grid_faces(40, 40);
  for (auto _ : state) benchmark::DoNotOptimize(coverage_from_mesh(mesh, 0.25));
}
BENCHMARK(BM_CoverageFromMesh)->Unit(benchmark::kMillisecond);

// ---- geometry-based wrinkles (paper §3.3); target: ≤ 150 ms per 640×480 height map ----------

void BM_GeometryBSplineFit(benchmark::State& state) {
  const HeightMap map = make_height_map(synthetic_depth(), synthetic_camera());
  for (auto _ : state) benchmark::DoNotOptimize(fit_bspline_surface(map));
}
BENCHMARK(BM_GeometryBSplineFit)->Unit(benchmark::kMillisecond);

// The target: the whole geometry analysis of the synthetic cloth (default parameters)...
void BM_GeometryAnalysis(benchmark::State& state) {
  const HeightMap map = make_height_map(synthetic_depth(), synthetic_camera());
  for (auto _ : state) benchmark::DoNotOptimize(analyse_geometry(map));
}
BENCHMARK(BM_GeometryAnalysis)->Unit(benchmark::kMillisecond);

// ...and of a real Kinect image (its ragged mask makes many partial patches), with the
// default and the Kinect parameters.
void BM_GeometryAnalysisReal(benchmark::State& state) {
  const HeightMap map = make_height_map(real_depth(), Camera::kinect_v1());
  for (auto _ : state) benchmark::DoNotOptimize(analyse_geometry(map));
}
BENCHMARK(BM_GeometryAnalysisReal)->Unit(benchmark::kMillisecond);

void BM_GeometryAnalysisRealKinectParams(benchmark::State& state) {
  const HeightMap map = make_height_map(real_depth(), Camera::kinect_v1());
  const GeometryParams params = kinect_geometry_params();
  for (auto _ : state) benchmark::DoNotOptimize(analyse_geometry(map, params));
}
BENCHMARK(BM_GeometryAnalysisRealKinectParams)->Unit(benchmark::kMillisecond);

// The whole pipeline as episodes and `clothloop perceive` run it (perceive(): fitted plane,
// Kinect parameter set, the method's wrinkles, the local index from geometry, flatness).
void BM_PerceiveReal(benchmark::State& state, WrinkleMethod method) {
  PerceptionOptions options;
  options.method = method;
  options.flat_area_m2 = 0.25;
  for (auto _ : state) benchmark::DoNotOptimize(perceive(real_depth(), Camera::kinect_v1(), options));
}
BENCHMARK_CAPTURE(BM_PerceiveReal, geometry, WrinkleMethod::geometry)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PerceiveReal, clustering, WrinkleMethod::clustering)->Unit(benchmark::kMillisecond);

// Issue 13's scaling: the whole pipeline as episodes run it (table plane from the pose, the
// method's wrinkles, the local index from geometry) at 640 × 480 (arg 1) and 1280 × 960 (2).
void BM_PerceiveSyntheticAtScale(benchmark::State& state, WrinkleMethod method) {
  const Camera camera = scaled_camera(int(state.range(0)));
  const cv::Mat1f depth = synthetic_depth_seen_by(camera);
  PerceptionOptions options = PerceptionOptions::known_table({Eigen::Vector3d::UnitZ(), 0.0}, 0.25);
  options.method = method;
  for (auto _ : state) benchmark::DoNotOptimize(perceive(depth, camera, options));
  state.counters["pixels"] = double(camera.width) * camera.height;
}
BENCHMARK_CAPTURE(BM_PerceiveSyntheticAtScale, geometry, WrinkleMethod::geometry)
    ->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PerceiveSyntheticAtScale, clustering, WrinkleMethod::clustering)
    ->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
