// The paper's point-cloud depth path (Sun et al. §3.1.2): visible particles (Katz 2007
// hidden-point removal, hidden_point_removal.cpp) -> camera grid -> Keys 1981 cubic
// convolution (cubic_convolution.cpp). docs/rendering.md, "The paper's point-cloud depth
// path", explains the interpretation; in short, per frame:
//  1. HPR from the camera centre marks each particle visible or hidden.
//  2. Footprint: mesh triangles with a visible corner are projected and scanned over the
//     pixel centres; where two overlap (only along occluding fold edges) the nearer wins.
//     Triangles of hidden particles fill only what no such triangle covers: the band just
//     beyond an occluding edge that Katz's operator hides although it is in view.
//     Each covered pixel keeps the triangle's perspective-correct (row, col) grid coordinates.
//  3. Depth: the pixel ray is intersected with the surface that Keys' kernel interpolates
//     over the particle grid (Newton on the grid coordinates, started from step 2), so the
//     range map samples the cubic-convolution surface exactly at the pixel centres.
//  4. Table: exact ray–box intersection; the cloth is hidden where it lies behind the table.
#include "clothloop/render/point_depth.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "cubic_convolution.h"

namespace clothloop {
namespace {

// Same colours and light as the OSMesa renderer (renderer.cpp), so the two paths look alike.
constexpr double cloth_colour[3] = {0.20, 0.42, 0.85};  // RGB in [0, 1]
constexpr double table_colour[3] = {0.80, 0.70, 0.52};
constexpr double background_level = 0.12;
constexpr double ambient_level = 0.25;

// Cloth lying exactly on the table top is seen as cloth (as in the Renderer, which pushes the
// table back in its z-buffer); cloth more than this behind the table surface is hidden by it.
constexpr double table_tie_m = 5e-4;
// Particles nearer than this to the camera plane (or behind it) are not imaged.
constexpr double min_camera_z_m = 1e-4;
// Newton on the grid coordinates: stop when the ray misses the surface by less than this (m),
constexpr double newton_tolerance_m = 1e-9;
constexpr int newton_max_iterations = 5;
// or when the step is this small (grid cells): the point is then S + S_r Δr + S_c Δc, whose
// error ½|S''| Δ² stays below 3 µm even where the cloth turns 180° within one cell.
constexpr double newton_first_order_cells = 0.02;
// Give up (keep the triangle's depth) if the solution wanders this far (grid cells) from the
// triangle's point: the ray then meets the cubic surface elsewhere, e.g. near a sharp fold.
constexpr double newton_max_travel_cells = 1.0;

// Lambert + ambient with the light of the Renderer, one BGR pixel.
struct Shader {
  Eigen::Vector3d light = Eigen::Vector3d(0.45, 0.55, 0.75).normalized();  // towards the light

  cv::Vec3b operator()(const double rgb[3], const Eigen::Vector3d& normal_world) const {
    const double length = normal_world.norm();
    // abs(): the cloth is double-sided, whichever face the camera sees is lit alike.
    const double lambert = length > 0 ? std::abs(normal_world.dot(light)) / length : 1.0;
    const double level = ambient_level + (1.0 - ambient_level) * lambert;
    const auto byte = [&](double c) { return uchar(std::clamp(c * level, 0.0, 1.0) * 255.0 + 0.5); };
    return {byte(rgb[2]), byte(rgb[1]), byte(rgb[0])};  // BGR
  }
};

// Per-thread buffers reused across frames (render_points stays a free, thread-safe function).
struct Scratch {
  cv::Mat1i face;                           // footprint triangle nearest at each pixel, −1 = none
  cv::Mat2f param;                          // its (row, col) grid coordinates, or barycentrics
  std::vector<Eigen::Vector3d> in_camera;   // particles in the camera frame
  std::vector<char> face_is_cell;           // face joins grid neighbours: Keys surface applies
  std::vector<char> face_is_seen;           // face has a visible corner
  detail::KeysGrid surface;
};
thread_local Scratch scratch;

void validate(const ClothMesh& cloth, const Camera& camera) {
  if (camera.width < 1 || camera.height < 1 || !(camera.fx > 0) || !(camera.fy > 0))
    throw std::invalid_argument("render_points: camera needs a positive size and focal lengths");
  const size_t n = cloth.positions.size();
  for (const auto& f : cloth.faces)
    for (int index : f)
      if (index < 0 || size_t(index) >= n)
        throw std::invalid_argument("render_points: cloth face index " + std::to_string(index) +
                                    " outside the " + std::to_string(n) + " nodes");
}

bool use_grid_surface(const ClothMesh& cloth) { return cloth.is_grid() && cloth.rows >= 2 && cloth.cols >= 2; }

// Step 2: scan triangles over the pixel centres with a nearest-wins test on the triangles'
// (linear) depth, written to `depth`. Perspective-correct barycentrics λ' (from the
// screen-space ones λ by λ'_k ∝ λ_k / z_k) give the grid coordinates of the pixel's point.
// Triangles touching a visible particle ("seen" triangles) are scanned first; triangles of
// hidden particles only fill pixels that no seen triangle covers (the band Katz's operator
// hides beyond an occluding edge; see PointDepthParams::fill_behind_edges).
class FootprintScanner {
 public:
  FootprintScanner(const ClothMesh& cloth, const Camera& camera, bool grid, Scratch& s, cv::Mat1f& depth)
      : cloth_(cloth), camera_(camera), grid_(grid), s_(s), depth_(depth) {
    depth_.setTo(std::numeric_limits<float>::infinity());
    s_.face.create(camera.height, camera.width);
    s_.face.setTo(-1);
    s_.param.create(camera.height, camera.width);
    s_.face_is_cell.assign(cloth.faces.size(), 0);
    s_.face_is_seen.assign(cloth.faces.size(), 0);
  }

  void scan(size_t f, bool seen) {
    const auto& corners = cloth_.faces[f];
    s_.face_is_seen[f] = seen ? 1 : 0;
    Eigen::Vector3d p[3];
    double qu[3], qv[3], row[3] = {0, 0, 0}, col[3] = {0, 0, 0};
    for (int k = 0; k < 3; ++k) {
      p[k] = s_.in_camera[size_t(corners[size_t(k)])];
      if (!(p[k].z() > min_camera_z_m)) return;
      qu[k] = camera_.fx * p[k].x() / p[k].z() + camera_.cx;
      qv[k] = camera_.fy * p[k].y() / p[k].z() + camera_.cy;
      if (grid_) {
        row[k] = corners[size_t(k)] / cloth_.cols;
        col[k] = corners[size_t(k)] % cloth_.cols;
      }
    }
    const double area = (qu[1] - qu[0]) * (qv[2] - qv[0]) - (qu[2] - qu[0]) * (qv[1] - qv[0]);
    if (std::abs(area) < 1e-12) return;  // seen edge-on: covers no pixel centre
    bool cell = grid_;
    for (int k = 0; k < 3 && cell; ++k)
      cell = std::abs(row[k] - row[(k + 1) % 3]) <= 1 && std::abs(col[k] - col[(k + 1) % 3]) <= 1;
    s_.face_is_cell[f] = cell ? 1 : 0;
    // Pixel-centre bounding box, clamped in floating point first (a corner close to the camera
    // plane may project very far out).
    const auto first = [](double lo, int size) { return int(std::ceil(std::clamp(lo, 0.0, double(size)))); };
    const auto last = [](double hi, int size) { return int(std::floor(std::clamp(hi, -1.0, double(size - 1)))); };
    const int u0 = first(std::min({qu[0], qu[1], qu[2]}), camera_.width),
              u1 = last(std::max({qu[0], qu[1], qu[2]}), camera_.width),
              v0 = first(std::min({qv[0], qv[1], qv[2]}), camera_.height),
              v1 = last(std::max({qv[0], qv[1], qv[2]}), camera_.height);
    for (int v = v0; v <= v1; ++v)
      for (int u = u0; u <= u1; ++u) {
        double lambda[3];
        for (int k = 0; k < 3; ++k) {  // edge function of the edge opposite corner k
          const int a = (k + 1) % 3, b = (k + 2) % 3;
          lambda[k] = ((qu[b] - qu[a]) * (v - qv[a]) - (qv[b] - qv[a]) * (u - qu[a])) / area;
        }
        if (lambda[0] < -1e-9 || lambda[1] < -1e-9 || lambda[2] < -1e-9) continue;
        const int current = s_.face(v, u);
        if (!seen && current >= 0 && s_.face_is_seen[size_t(current)]) continue;  // seen wins
        const double z = 1.0 / (lambda[0] / p[0].z() + lambda[1] / p[1].z() + lambda[2] / p[2].z());
        if (!(z < depth_(v, u))) continue;
        double correct[3];
        for (int k = 0; k < 3; ++k) correct[k] = lambda[k] / p[k].z() * z;
        depth_(v, u) = float(z);
        s_.face(v, u) = int(f);
        s_.param(v, u) = cell ? cv::Vec2f(float(correct[0] * row[0] + correct[1] * row[1] + correct[2] * row[2]),
                                          float(correct[0] * col[0] + correct[1] * col[1] + correct[2] * col[2]))
                              : cv::Vec2f(float(correct[1]), float(correct[2]));
      }
  }

 private:
  const ClothMesh& cloth_;
  const Camera& camera_;
  bool grid_;
  Scratch& s_;
  cv::Mat1f& depth_;
};

void rasterise_footprint(const ClothMesh& cloth, const std::vector<char>& visible, const Camera& camera,
                         const PointDepthParams& params, bool grid, Scratch& s, cv::Mat1f& depth) {
  FootprintScanner scanner(cloth, camera, grid, s, depth);
  std::vector<size_t> hidden_faces;
  for (size_t f = 0; f < cloth.faces.size(); ++f) {
    const auto& c = cloth.faces[f];
    if (visible[size_t(c[0])] || visible[size_t(c[1])] || visible[size_t(c[2])])
      scanner.scan(f, true);
    else
      hidden_faces.push_back(f);
  }
  if (params.fill_behind_edges)
    for (size_t f : hidden_faces) scanner.scan(f, false);
}

// Step 3: the point where the camera-frame ray t·(dx, dy, 1) meets the Keys surface S(r, c).
// Solves S_x − dx S_z = 0, S_y − dy S_z = 0 by Newton from (row, col). Returns false (leave
// the triangle's depth) if the Jacobian degenerates or the iteration wanders off.
bool intersect_surface(const detail::KeysGrid& surface, double dx, double dy, double row, double col,
                       Eigen::Vector3d& point, Eigen::Vector3d& normal) {
  const double row0 = row, col0 = col;
  const auto on_grid = [&](double r, double c) {  // off the grid the ray misses the surface
    return r > -1e-6 && c > -1e-6 && r < surface.rows() - 1 + 1e-6 && c < surface.cols() - 1 + 1e-6;
  };
  for (int iteration = 0; iteration < newton_max_iterations; ++iteration) {
    const detail::KeysGrid::Sample s = surface.evaluate(row, col);
    const double fx = s.value.x() - dx * s.value.z(), fy = s.value.y() - dy * s.value.z();
    normal = s.d_row.cross(s.d_col);
    if (std::abs(fx) < newton_tolerance_m && std::abs(fy) < newton_tolerance_m) {
      point = s.value;
      return point.z() > 0;
    }
    const double a = s.d_row.x() - dx * s.d_row.z(), b = s.d_col.x() - dx * s.d_col.z();
    const double c = s.d_row.y() - dy * s.d_row.z(), d = s.d_col.y() - dy * s.d_col.z();
    const double det = a * d - b * c;
    if (!(std::abs(det) > 1e-18)) return false;
    const double step_row = -(d * fx - b * fy) / det, step_col = -(a * fy - c * fx) / det;
    row += step_row;
    col += step_col;
    if (!on_grid(row, col) || std::abs(row - row0) + std::abs(col - col0) > newton_max_travel_cells) return false;
    if (std::abs(step_row) + std::abs(step_col) < newton_first_order_cells) {
      point = s.value + step_row * s.d_row + step_col * s.d_col;
      return point.z() > 0;
    }
  }
  return false;
}

// The table box of Table::corners_W(): exact ray intersection in the box's own frame, where
// it is axis-aligned: [−sx/2, sx/2] × [−sy/2, sy/2] × [−thickness, 0] (slab method).
struct TableBox {
  Eigen::Matrix3d camera_to_table;  // rotation: camera-frame directions to the table frame
  Eigen::Matrix3d table_to_world;   // R_WT
  Eigen::Vector3d origin;           // camera centre in the table frame
  Eigen::Vector3d low, high;

  TableBox(const Table& table, const Camera& camera) {
    table_to_world = table.X_WT.linear();
    camera_to_table = table_to_world.transpose() * camera.camera_to_world.linear();
    origin = table.X_WT.inverse() * camera.centre();
    low = {-table.half_size[0], -table.half_size[1], -table.depth};
    high = {table.half_size[0], table.half_size[1], 0.0};
  }

  // Ray parameter of the entry point along the camera-frame direction (dx, dy, 1) — with
  // z = 1 it is the optical-axis depth — or NaN if the ray misses; and the entry face
  // (2 · axis + 1 for the high face of that axis, 2 · axis for the low one; 5 = the top).
  double hit(double dx, double dy, int& face) const {
    const Eigen::Vector3d d = camera_to_table * Eigen::Vector3d(dx, dy, 1.0);
    // Fast path, most pixels: from above, a ray that meets the top rectangle enters there.
    if (origin.z() > 0 && d.z() < 0) {
      const double t = -origin.z() / d.z();
      const double x = origin.x() + t * d.x(), y = origin.y() + t * d.y();
      if (x >= low.x() && x <= high.x() && y >= low.y() && y <= high.y()) {
        face = 5;
        return t;
      }
    }
    double enter = -std::numeric_limits<double>::infinity(), leave = -enter;
    int enter_axis = -1;
    double enter_sign = 0;
    for (int k = 0; k < 3; ++k) {
      if (std::abs(d[k]) < 1e-15) {
        if (origin[k] < low[k] || origin[k] > high[k]) return std::numeric_limits<double>::quiet_NaN();
        continue;
      }
      double t0 = (low[k] - origin[k]) / d[k], t1 = (high[k] - origin[k]) / d[k];
      double sign = -1;  // entering through the low face: outward normal −axis
      if (t0 > t1) {
        std::swap(t0, t1);
        sign = 1;
      }
      if (t0 > enter) {
        enter = t0;
        enter_axis = k;
        enter_sign = sign;
      }
      leave = std::min(leave, t1);
    }
    if (!(enter <= leave) || !(enter > 0) || enter_axis < 0) return std::numeric_limits<double>::quiet_NaN();
    face = 2 * enter_axis + (enter_sign > 0 ? 1 : 0);
    return enter;
  }

  // Outward normal of a face of hit() in the world frame.
  Eigen::Vector3d face_normal(int face) const { return (face % 2 ? 1.0 : -1.0) * table_to_world.col(face / 2); }
};

}  // namespace

RenderResult render_points(const ClothMesh& cloth, const Table& table, const Camera& camera,
                           const PointDepthParams& params) {
  RenderResult result;
  render_points(cloth, table, camera, params, result);
  return result;
}

void render_points(const ClothMesh& cloth, const Table& table, const Camera& camera,
                   const PointDepthParams& params, RenderResult& result) {
  validate(cloth, camera);
  const int w = camera.width, h = camera.height;
  result.depth.create(h, w);
  result.cloth_mask.create(h, w);
  result.rgb.create(h, w);
  result.camera = camera;
  Scratch& s = scratch;

  // Step 1: which particles the camera sees (Katz 2007).
  const std::vector<char> visible = visible_points(cloth.positions, camera.centre(), params.hpr_gamma);

  const Eigen::Isometry3d world_to_camera = camera.camera_to_world.inverse();
  s.in_camera.resize(cloth.positions.size());
  for (size_t i = 0; i < cloth.positions.size(); ++i) s.in_camera[i] = world_to_camera * cloth.positions[i];
  const bool grid = use_grid_surface(cloth);
  if (grid) s.surface.assign(cloth.rows, cloth.cols, s.in_camera, params.keys_a);

  // Step 2 writes the triangles' depth into result.depth (+inf = no cloth); steps 3–4 below
  // replace it pixel by pixel with the final depth.
  rasterise_footprint(cloth, visible, camera, params, grid, s, result.depth);

  const Eigen::Matrix3d camera_to_world_rotation = camera.camera_to_world.linear();
  const TableBox box(table, camera);
  const Shader shade;
  const uchar grey = uchar(background_level * 255 + 0.5);
  cv::Vec3b table_face_colour[6];  // flat faces: one colour each
  for (int face = 0; face < 6; ++face) table_face_colour[face] = shade(table_colour, box.face_normal(face));
  for (int v = 0; v < h; ++v) {
    float* depth_row = result.depth[v];
    uchar* mask_row = result.cloth_mask[v];
    cv::Vec3b* rgb_row = result.rgb[v];
    const int* face_row = s.face[v];
    const cv::Vec2f* param_row = s.param[v];
    const double dy = (v - camera.cy) / camera.fy;
    for (int u = 0; u < w; ++u) {
      const double dx = (u - camera.cx) / camera.fx;
      double cloth_depth = std::numeric_limits<double>::quiet_NaN();
      Eigen::Vector3d cloth_normal_world = Eigen::Vector3d::Zero();
      if (const int f = face_row[u]; f >= 0) {
        Eigen::Vector3d point, normal;
        if (s.face_is_cell[size_t(f)] &&
            intersect_surface(s.surface, dx, dy, param_row[u][0], param_row[u][1], point, normal)) {
          cloth_depth = point.z();
          cloth_normal_world = camera_to_world_rotation * normal;
        } else {  // the footprint triangle's own plane (non-grid meshes, or Newton gave up)
          const auto& c = cloth.faces[size_t(f)];
          const Eigen::Vector3d& a = cloth.positions[size_t(c[0])];
          cloth_depth = depth_row[u];
          cloth_normal_world = (cloth.positions[size_t(c[1])] - a).cross(cloth.positions[size_t(c[2])] - a);
        }
      }
      int table_face = 0;
      const double table_depth = box.hit(dx, dy, table_face);
      const bool cloth_seen = std::isfinite(cloth_depth) &&
                              !(table_depth < cloth_depth - table_tie_m);  // NaN table: cloth seen
      if (cloth_seen) {
        depth_row[u] = float(cloth_depth);
        mask_row[u] = 255;
        rgb_row[u] = shade(cloth_colour, cloth_normal_world);
      } else if (std::isfinite(table_depth)) {
        depth_row[u] = float(table_depth);
        mask_row[u] = 0;
        rgb_row[u] = table_face_colour[table_face];
      } else {
        depth_row[u] = std::numeric_limits<float>::quiet_NaN();
        mask_row[u] = 0;
        rgb_row[u] = cv::Vec3b(grey, grey, grey);
      }
    }
  }
}

DepthDifference depth_difference(const cv::Mat1f& a, const cv::Mat1f& b, const cv::Mat1b& mask) {
  if (a.size() != b.size() || (!mask.empty() && mask.size() != a.size()))
    throw std::invalid_argument("depth_difference: images and mask must have the same size");
  std::vector<double> differences;
  for (int v = 0; v < a.rows; ++v)
    for (int u = 0; u < a.cols; ++u) {
      if (!mask.empty() && !mask(v, u)) continue;
      const float x = a(v, u), y = b(v, u);
      if (std::isfinite(x) && std::isfinite(y)) differences.push_back(std::abs(double(x) - double(y)));
    }
  DepthDifference out;
  out.pixels = int(differences.size());
  if (differences.empty()) {
    out.mean_abs_m = out.p95_abs_m = out.max_abs_m = std::numeric_limits<double>::quiet_NaN();
    return out;
  }
  double sum = 0;
  for (double d : differences) sum += d;
  out.mean_abs_m = sum / double(differences.size());
  out.max_abs_m = *std::max_element(differences.begin(), differences.end());
  // Nearest rank: the smallest value with at least 95 % of the differences at or below it.
  // Integer arithmetic: ceil(0.95 n) without floating-point round-off at exact multiples.
  const size_t rank = (95 * differences.size() + 99) / 100;
  const auto p95 = differences.begin() + std::ptrdiff_t(rank - 1);
  std::nth_element(differences.begin(), p95, differences.end());
  out.p95_abs_m = *p95;
  return out;
}

}  // namespace clothloop
