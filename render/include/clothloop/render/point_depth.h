// The paper's depth path (Sun et al. §3.1.2, scene key camera.depth_source: points): the
// cloth particles as a point cloud, hidden points removed (Katz, Tal & Basri 2007, "Direct
// visibility of point sets"), a range map built on the camera grid by cubic convolution
// (Keys 1981, "Cubic convolution interpolation for digital image processing").
// A second depth source beside the OSMesa Renderer, with the same RenderResult, so perception
// can take either. Pure CPU; no OpenGL context. docs/rendering.md, "The paper's point-cloud
// depth path", describes the interpretation and its limits.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "clothloop/core/camera.h"
#include "clothloop/core/cloth_mesh.h"
#include "clothloop/core/scene.h"
#include "clothloop/render/renderer.h"

namespace clothloop {

/// Parameters of render_points(). Defaults suit the default scene's cloth (40×40 nodes, 0.5 m)
/// seen from about 1 m.
struct PointDepthParams {
  /// Katz 2007 radius exponent γ: particles are flipped about the camera centre on a sphere of
  /// radius R = max‖p_i − C‖ · 10^γ. Smaller γ hides more: a layer is recognised as hidden
  /// when it lies more than about R·(s/d)²/2 behind the layer above it (s node spacing, d
  /// distance to the camera; 0.9 mm for γ = 1, s = 12.8 mm, d = 1 m). Larger γ keeps more
  /// points of sharp concave creases visible but lets thinner layer gaps through.
  double hpr_gamma = 1.0;
  /// Keys 1981 kernel parameter a; −0.5 is the only value with third-order accuracy
  /// (reproduces polynomials of degree ≤ 2 exactly).
  double keys_a = -0.5;
  /// Katz's operator also hides the particles in a band just beyond an occluding edge (a
  /// fold's rim), of width about d·sqrt(gap / R) (1.7 cm for a 3 mm gap at 1 m, γ = 1),
  /// although they are in view. true: pixels that no triangle with a visible particle covers
  /// are filled from the nearest triangle of hidden particles, so the cloth has no holes
  /// there. false: the raw HPR footprint (such pixels show the table or nothing).
  bool fill_behind_edges = true;
};

/// Katz–Tal–Basri hidden-point removal: which points are visible from `viewpoint` (world
/// frame, metres, usually Camera::centre()). Points are flipped about the viewpoint on a
/// sphere of radius R = max‖p_i − viewpoint‖ · 10^gamma; a point is visible (1) when its
/// flipped image is a vertex of the convex hull of the flipped points and the viewpoint,
/// hidden (0) otherwise. Returns one flag per point, in input order. Fewer than 4 points, or
/// a degenerate (flat) configuration, counts all as visible. A point at the viewpoint is
/// visible. Uses Qhull (libqhull_r).
std::vector<char> visible_points(const std::vector<Eigen::Vector3d>& points_world,
                                 const Eigen::Vector3d& viewpoint, double gamma);

/// Range map of the cloth on the table from the cloth particles, in the frame and units of
/// Renderer::render (docs/rendering.md "Conventions"):
/// * depth: metres along the optical axis (camera-frame z) at each pixel centre, NaN = none;
/// * cloth_mask: 255 where the cloth is seen: pixels covered by the image of mesh triangles
///   with a visible particle (visible_points from Camera::centre(); see fill_behind_edges for
///   the other triangles), unless the cloth there lies behind the table;
/// * rgb: Lambert shading with the Renderer's colours and light (normals of the
///   interpolated surface), table and background as in the Renderer.
/// Cloth depth: for a grid mesh (ClothMesh::is_grid, rows, cols ≥ 2) the pixel ray is
/// intersected with the surface that Keys cubic convolution interpolates over the particles'
/// (row, col) grid; other meshes fall back to the triangles' planes (linear interpolation).
/// Table depth: exact ray intersection with the table box of Table::corners_W().
/// Throws std::invalid_argument for a face index outside the mesh or a camera with
/// non-positive size or focal lengths. Thread-safe (per-thread scratch buffers).
RenderResult render_points(const ClothMesh& cloth, const Table& table, const Camera& camera,
                           const PointDepthParams& params = {});

/// As above, reusing the images already in `result` (no image allocation when sizes match).
void render_points(const ClothMesh& cloth, const Table& table, const Camera& camera,
                   const PointDepthParams& params, RenderResult& result);

/// Statistics of |a − b| (metres) over the pixels where both depths are finite and the mask
/// is non-zero (an empty mask selects every pixel). p95 is the nearest-rank 95th percentile.
/// With no such pixel, pixels = 0 and the statistics are NaN.
struct DepthDifference {
  double mean_abs_m = 0.0;
  double p95_abs_m = 0.0;
  double max_abs_m = 0.0;
  int pixels = 0;
};

/// Compares two depth maps of one camera (e.g. render_points against Renderer::render of the
/// same state; pass the AND of both cloth masks to compare the cloth only). Throws
/// std::invalid_argument if the sizes differ.
DepthDifference depth_difference(const cv::Mat1f& a, const cv::Mat1f& b, const cv::Mat1b& mask);

}  // namespace clothloop
