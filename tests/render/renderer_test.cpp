// The renderer against analytic truth: planes, a hemisphere, occlusion, the pixel convention
// and an independent CPU ray caster.
#include "clothloop/render/renderer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <thread>

#include "render/test_meshes.h"

namespace clothloop {
namespace {

using test::grid_mesh;

// Nothing in the renderer may need a display server: run the whole binary without one.
class NoDisplayEnvironment : public ::testing::Environment {
 public:
  void SetUp() override {
    unsetenv("DISPLAY");
    unsetenv("WAYLAND_DISPLAY");
  }
};
[[maybe_unused]] auto* const no_display = ::testing::AddGlobalTestEnvironment(new NoDisplayEnvironment);

TableParams default_table() { return TableParams{}; }

TEST(Renderer, RunsWithoutADisplay) {
  ASSERT_EQ(std::getenv("DISPLAY"), nullptr);
  setenv("DISPLAY", ":987", 1);  // a display that does not exist must not matter either
  Renderer renderer(64, 48);
  const RenderResult result = renderer.render(ClothMesh{}, default_table(), Camera::looking_down(1.0, 64, 48, 52.5, 52.5));
  unsetenv("DISPLAY");
  EXPECT_NEAR(result.depth(24, 32), 1.0f, 1e-4);
}

TEST(Renderer, FlatClothDepthIsCameraHeightMinusClothHeight) {
  const double camera_height = 1.0, cloth_height = 0.05;
  Renderer renderer(640, 480);
  const Camera camera = Camera::looking_down(camera_height);
  const ClothMesh cloth = grid_mesh(40, 40, -0.25, 0.25, -0.25, 0.25, [&](double, double) { return cloth_height; });
  TableParams table;
  table.size = {2.0, 2.0};  // fills the whole 1.22 m × 0.91 m view
  const RenderResult result = renderer.render(cloth, table, camera);
  ASSERT_EQ(result.depth.rows, 480);
  ASSERT_EQ(result.depth.cols, 640);
  int cloth_pixels = 0;
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u) {
      const float z = result.depth(v, u);
      ASSERT_TRUE(std::isfinite(z)) << u << "," << v;
      if (result.cloth_mask(v, u)) {
        ++cloth_pixels;
        ASSERT_NEAR(z, camera_height - cloth_height, 0.0005) << u << "," << v;
      } else {
        ASSERT_NEAR(z, camera_height, 0.0005) << u << "," << v;  // the table top
      }
    }
  // The mask covers the projected square (0.5 m · fx / 0.95 m)² up to its one-pixel border.
  const double side_px = 0.5 * camera.fx / (camera_height - cloth_height);
  EXPECT_NEAR(cloth_pixels, side_px * side_px, 4 * side_px);
}

TEST(Renderer, PixelCentresFollowTheOpenCvConvention) {
  // A rectangle whose edges project to half-integer pixel coordinates must cover exactly the
  // pixel centres u = 100..102, v = 50..51 (row 0 at the top of the image).
  Renderer renderer(320, 240);
  const Camera camera = Camera::looking_down(1.0, 320, 240, 300.0, 310.0);
  const double depth = 1.0 - 0.1;  // cloth 10 cm above the table
  const Eigen::Vector3d a = camera.point_in_world(99.5, 49.5, depth), b = camera.point_in_world(102.5, 51.5, depth);
  const ClothMesh cloth = grid_mesh(2, 2, std::min(a.x(), b.x()), std::max(a.x(), b.x()),
                                    std::min(a.y(), b.y()), std::max(a.y(), b.y()),
                                    [](double, double) { return 0.1; });
  const RenderResult result = renderer.render(cloth, default_table(), camera);
  for (int v = 0; v < 240; ++v)
    for (int u = 0; u < 320; ++u) {
      const bool inside = u >= 100 && u <= 102 && v >= 50 && v <= 51;
      EXPECT_EQ(result.cloth_mask(v, u) != 0, inside) << u << "," << v;
    }
}

// Optical-axis depth of the plane n·p = c along the ray of pixel (u, v); NaN if parallel.
double plane_depth(const Camera& camera, double u, double v, const Eigen::Vector3d& n, double c) {
  const test::Ray ray = test::pixel_ray(camera, u, v);
  return (c - n.dot(ray.origin)) / n.dot(ray.direction);
}

TEST(Renderer, TiltedPlaneMatchesAnalyticDepth) {
  // Plane z = 0.4 + 0.3 y over 2 m × 2 m seen by a camera tilted 20° about a skew axis.
  const Camera camera = test::tilted_camera(1.5, 20.0, {1.0, 0.5, 0.0});
  const ClothMesh plane = grid_mesh(3, 3, -1.0, 1.0, -1.0, 1.0, [](double, double y) { return 0.4 + 0.3 * y; });
  const Eigen::Vector3d normal(0.0, -0.3, 1.0);  // n·p = 0.4
  Renderer renderer(640, 480);
  const RenderResult result = renderer.render(plane, default_table(), camera);
  int checked = 0;
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u) {
      const double expected = plane_depth(camera, u, v, normal, 0.4);
      const Eigen::Vector3d hit = camera.point_in_world(u, v, expected);
      const bool inside = std::abs(hit.x()) < 0.99 && std::abs(hit.y()) < 0.99;
      if (!inside) continue;
      ASSERT_EQ(result.cloth_mask(v, u), 255) << u << "," << v;
      ASSERT_NEAR(result.depth(v, u), expected, 0.0005) << u << "," << v;
      ++checked;
    }
  EXPECT_GT(checked, 100000);  // most of the image is on the plane
}

// A hemisphere (radius r, centre at the origin, pole up) tessellated in polar rings.
ClothMesh hemisphere(double r, int rings, int sectors) {
  ClothMesh mesh;
  mesh.positions.emplace_back(0.0, 0.0, r);
  for (int i = 1; i <= rings; ++i) {
    const double polar = M_PI / 2 * i / rings;
    for (int j = 0; j < sectors; ++j) {
      const double azimuth = 2 * M_PI * j / sectors;
      mesh.positions.emplace_back(r * std::sin(polar) * std::cos(azimuth),
                                  r * std::sin(polar) * std::sin(azimuth), r * std::cos(polar));
    }
  }
  const auto node = [&](int ring, int j) { return 1 + (ring - 1) * sectors + (j % sectors); };
  for (int j = 0; j < sectors; ++j) mesh.faces.push_back({0, node(1, j), node(1, j + 1)});
  for (int i = 1; i < rings; ++i)
    for (int j = 0; j < sectors; ++j) {
      mesh.faces.push_back({node(i, j), node(i + 1, j), node(i + 1, j + 1)});
      mesh.faces.push_back({node(i, j), node(i + 1, j + 1), node(i, j + 1)});
    }
  return mesh;
}

TEST(Renderer, HemisphereMatchesAnalyticDepthWithinTessellationBound) {
  const double radius = 0.2;
  const int rings = 48, sectors = 192;
  const Camera camera = Camera::looking_down(1.0);
  Renderer renderer(640, 480);
  const RenderResult result = renderer.render(hemisphere(radius, rings, sectors), default_table(), camera);
  // Vertices lie on the sphere, so the faceted surface lies inside it by at most the sagitta
  // of the largest angular step; along a ray that deviation grows as 1 / cos(incidence).
  const double step = std::max(M_PI / 2 / rings, 2 * M_PI / sectors);
  const double sagitta = radius * (1 - std::cos(step));
  int checked = 0;
  double worst = 0;
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u) {
      const test::Ray ray = test::pixel_ray(camera, u, v);
      // Ray–sphere intersection (nearest root) for the analytic depth.
      const double a = ray.direction.squaredNorm(), b = 2 * ray.direction.dot(ray.origin),
                   c = ray.origin.squaredNorm() - radius * radius;
      const double discriminant = b * b - 4 * a * c;
      if (discriminant <= 0) continue;
      const double t = (-b - std::sqrt(discriminant)) / (2 * a);
      const Eigen::Vector3d hit = ray.origin + t * ray.direction;
      const double cos_incidence = std::abs(hit.normalized().dot(ray.direction.normalized()));
      if (cos_incidence < 0.5 || hit.z() < 0.01) continue;  // grazing rim: tessellation dominates
      const double bound = std::min(0.001, sagitta / cos_incidence + 1e-5);
      ASSERT_EQ(result.cloth_mask(v, u), 255) << u << "," << v;
      const double error = std::abs(result.depth(v, u) - t);
      ASSERT_LE(error, bound) << u << "," << v;
      worst = std::max(worst, error);
      ++checked;
    }
  EXPECT_GT(checked, 20000);
  EXPECT_GT(worst, 0.0);  // the faceting is visible: the test would notice a smooth shortcut
}

TEST(Renderer, UpperOfTwoLayersHidesTheLower) {
  // A 0.4 m square at 10 mm and, overlapping half of it, a 0.2 m square 3 mm higher.
  const ClothMesh lower = grid_mesh(10, 10, -0.2, 0.2, -0.2, 0.2, [](double, double) { return 0.010; });
  const ClothMesh upper = grid_mesh(5, 5, 0.0, 0.2, -0.1, 0.1, [](double, double) { return 0.013; });
  const Camera camera = Camera::looking_down(1.0);
  Renderer renderer(640, 480);
  for (const ClothMesh& cloth : {test::merged(lower, upper), test::merged(upper, lower)}) {  // order-independent
    const RenderResult result = renderer.render(cloth, default_table(), camera);
    int upper_pixels = 0, lower_pixels = 0;
    for (int v = 0; v < 480; v += 2)
      for (int u = 0; u < 640; u += 2) {
        const Eigen::Vector3d p = camera.point_in_world(u, v, 0.99);
        const auto in = [&](double x0, double x1, double y0, double y1, double margin) {
          return p.x() > x0 + margin && p.x() < x1 - margin && p.y() > y0 + margin && p.y() < y1 - margin;
        };
        if (in(0.0, 0.2, -0.1, 0.1, 0.005)) {
          ++upper_pixels;
          ASSERT_EQ(result.cloth_mask(v, u), 255);
          ASSERT_NEAR(result.depth(v, u), 1.0 - 0.013, 0.0005) << u << "," << v;
        } else if (in(-0.2, 0.2, -0.2, 0.2, 0.005) && !in(0.0, 0.2, -0.1, 0.1, -0.005)) {
          ++lower_pixels;
          ASSERT_EQ(result.cloth_mask(v, u), 255);
          ASSERT_NEAR(result.depth(v, u), 1.0 - 0.010, 0.0005) << u << "," << v;
        }
      }
    EXPECT_GT(upper_pixels, 2000);
    EXPECT_GT(lower_pixels, 4000);
  }
}

TEST(Renderer, TableHidesClothBelowItsTop) {
  // One layer inside the table box (hidden), one above it: the mask shows only the upper one.
  const ClothMesh hidden = grid_mesh(5, 5, -0.3, 0.0, -0.2, 0.2, [](double, double) { return -0.01; });
  const ClothMesh visible = grid_mesh(5, 5, 0.05, 0.3, -0.2, 0.2, [](double, double) { return 0.002; });
  const Camera camera = Camera::looking_down(1.0);
  Renderer renderer(640, 480);
  const RenderResult result = renderer.render(test::merged(hidden, visible), default_table(), camera);
  const Eigen::Vector3d hidden_px = camera.project({-0.15, 0.0, -0.01});
  const Eigen::Vector3d visible_px = camera.project({0.2, 0.0, 0.002});
  EXPECT_EQ(result.cloth_mask(int(hidden_px.y()), int(hidden_px.x())), 0);
  EXPECT_NEAR(result.depth(int(hidden_px.y()), int(hidden_px.x())), 1.0, 0.0005);  // the table top
  EXPECT_EQ(result.cloth_mask(int(visible_px.y()), int(visible_px.x())), 255);
  EXPECT_NEAR(result.depth(int(visible_px.y()), int(visible_px.x())), 0.998, 0.0005);
}

TEST(Renderer, ClothLyingExactlyOnTheTableIsSeen) {
  const ClothMesh cloth = grid_mesh(10, 10, -0.2, 0.2, -0.2, 0.2, [](double, double) { return 0.0; });
  Renderer renderer(640, 480);
  const RenderResult result = renderer.render(cloth, default_table(), Camera::looking_down(1.0));
  int cloth_pixels = 0;
  for (int v = 200; v < 280; ++v)
    for (int u = 280; u < 360; ++u) cloth_pixels += result.cloth_mask(v, u) != 0;
  EXPECT_EQ(cloth_pixels, 80 * 80);
}

TEST(Renderer, BackProjectedDepthRecoversMeshPoints) {
  // A wavy 40×40 cloth seen obliquely; each pixel's back-projected point must be where an
  // independent CPU ray cast through the same pixel centre hits the mesh.
  const ClothMesh cloth = grid_mesh(40, 40, -0.25, 0.25, -0.25, 0.25, [](double x, double y) {
    return 0.03 + 0.02 * std::sin(12 * x) * std::cos(10 * y);
  });
  const Camera camera = test::tilted_camera(0.9, 15.0, {0.3, 1.0, 0.0});
  Renderer renderer(640, 480);
  const RenderResult result = renderer.render(cloth, default_table(), camera);
  int checked = 0, disagreements = 0, rays = 0;
  for (int v = 0; v < 480; v += 4)
    for (int u = 0; u < 640; u += 4) {
      const auto hit = test::ray_cast(cloth, test::pixel_ray(camera, u, v));
      const bool masked = result.cloth_mask(v, u) != 0;
      if (hit) ++rays;
      if (hit.has_value() != masked) {  // allowed only on the silhouette (ties at edges)
        ++disagreements;
        continue;
      }
      if (!hit) continue;
      const Eigen::Vector3d expected = camera.centre() + *hit * test::pixel_ray(camera, u, v).direction;
      const Eigen::Vector3d recovered = camera.point_in_world(u, v, result.depth(v, u));
      ASSERT_LT((recovered - expected).norm(), 0.001) << u << "," << v;
      ++checked;
    }
  EXPECT_GT(checked, 3000);
  EXPECT_LT(disagreements, rays / 100);
}

TEST(Renderer, ColoursTellClothTableAndBackgroundApart) {
  // Camera over the table's +x edge: cloth, table and empty floor all in view.
  const Camera camera = Camera::looking_down(1.0, 640, 480, 525, 525, 0.6, 0.0);
  const ClothMesh cloth = grid_mesh(5, 5, 0.3, 0.5, -0.1, 0.1, [](double, double) { return 0.005; });
  Renderer renderer(640, 480);
  const RenderResult result = renderer.render(cloth, default_table(), camera);
  const cv::Vec3b cloth_bgr = result.rgb(240, int(camera.project({0.4, 0, 0.005}).x()));
  const cv::Vec3b table_bgr = result.rgb(240, int(camera.project({0.1, 0.3, 0}).x()));
  const cv::Vec3b floor_bgr = result.rgb(240, int(camera.project({0.9, 0, 0}).x()));
  EXPECT_GT(cloth_bgr[0], cloth_bgr[2] + 60);   // blue cloth
  EXPECT_GT(table_bgr[2], table_bgr[0] + 40);   // warm table
  EXPECT_LT(floor_bgr[0] + floor_bgr[1] + floor_bgr[2], 120);  // dark background
  EXPECT_TRUE(std::isnan(result.depth(240, int(camera.project({0.9, 0, 0}).x()))));
}

TEST(Renderer, ReusesItsContextAcrossFramesAndSizes) {
  Renderer renderer(640, 480);
  const TableParams table = default_table();
  RenderResult result;
  for (int frame = 0; frame < 3; ++frame) {
    const double height = 0.01 * (frame + 1);
    renderer.render(grid_mesh(8, 8, -0.2, 0.2, -0.2, 0.2, [&](double, double) { return height; }), table,
                    Camera::looking_down(1.0), result);
    EXPECT_NEAR(result.depth(240, 320), 1.0 - height, 0.0005);
  }
  const uchar* buffer = result.depth.data;
  renderer.render(ClothMesh{}, table, Camera::looking_down(1.0), result);
  EXPECT_EQ(result.depth.data, buffer);  // same size: no reallocation
  renderer.render(ClothMesh{}, table, Camera::looking_down(0.8, 200, 100, 160, 160), result);
  EXPECT_EQ(renderer.width(), 200);
  EXPECT_EQ(result.depth.size(), cv::Size(200, 100));
  EXPECT_NEAR(result.depth(50, 100), 0.8, 0.0005);
}

TEST(Renderer, SeveralRenderersAlternateAndRunInParallelThreads) {
  const auto flat_at = [](double height) {
    return grid_mesh(4, 4, -0.2, 0.2, -0.2, 0.2, [=](double, double) { return height; });
  };
  Renderer a(320, 240), b(320, 240);
  const Camera camera = Camera::looking_down(1.0, 320, 240, 260, 260);
  for (int i = 0; i < 2; ++i) {  // switching contexts within one thread
    EXPECT_NEAR(a.render(flat_at(0.01), default_table(), camera).depth(120, 160), 0.99, 0.0005);
    EXPECT_NEAR(b.render(flat_at(0.03), default_table(), camera).depth(120, 160), 0.97, 0.0005);
  }
  // One Renderer per thread (e.g. parallel benchmark episodes).
  double results[2] = {0, 0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 2; ++t)
    threads.emplace_back([&, t] {
      Renderer renderer(320, 240);
      for (int frame = 0; frame < 5; ++frame)
        results[t] = renderer.render(flat_at(0.02 * (t + 1)), default_table(), camera).depth(120, 160);
    });
  for (auto& thread : threads) thread.join();
  EXPECT_NEAR(results[0], 0.98, 0.0005);
  EXPECT_NEAR(results[1], 0.96, 0.0005);
}

TEST(Renderer, TiltedTableTopIsThePlaneThroughTheOriginRotatedAboutX) {
  TableParams table;
  table.size = {2.0, 2.0};
  table.tilt_deg = 10.0;
  const Camera camera = Camera::looking_down(1.0);
  Renderer renderer(640, 480);
  const RenderResult result = renderer.render(ClothMesh{}, table, camera);
  const double tilt = table.tilt_deg * M_PI / 180;
  const Eigen::Vector3d normal(0.0, -std::sin(tilt), std::cos(tilt));  // R_x(tilt) · z
  for (int v = 10; v < 480; v += 37)
    for (int u = 10; u < 640; u += 41) EXPECT_NEAR(result.depth(v, u), plane_depth(camera, u, v, normal, 0.0), 0.0005);
}

TEST(Renderer, RejectsFacesOutsideTheMesh) {
  ClothMesh cloth = grid_mesh(2, 2, 0, 0.1, 0, 0.1, [](double, double) { return 0.0; });
  cloth.faces.push_back({0, 1, 7});
  Renderer renderer(32, 32);
  EXPECT_THROW(renderer.render(cloth, default_table(), Camera::looking_down(1.0, 32, 32)), std::invalid_argument);
}

}  // namespace
}  // namespace clothloop
