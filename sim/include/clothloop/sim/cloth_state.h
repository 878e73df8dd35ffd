// The exact state of a simulated cloth and how it is stored on disk.
#pragma once

#include <Eigen/Core>
#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "clothloop/core/cloth_mesh.h"
#include "clothloop/core/scene.h"

namespace clothloop {

/// Everything needed to continue a simulation: mesh, node velocities (m/s), node masses (kg).
/// `rest_spacing` (m) is the flat grid spacing along x (columns) and y (rows); a grid cloth's
/// structural, shear and bending rest lengths derive from it. Zero for non-grid meshes, whose
/// rest lengths are the given edge lengths.
struct ClothState {
  ClothMesh mesh;
  std::vector<Eigen::Vector3d> velocities;
  std::vector<double> masses;
  std::array<double, 2> rest_spacing{0.0, 0.0};

  size_t size() const { return mesh.positions.size(); }
};

/// The scene's flat cloth, centred on the table, its lowest face `height` metres above the
/// table top (before tilt; a tilted table carries the cloth with it). Velocities zero, equal masses.
ClothState flat_cloth(const Scene& scene, double height);

/// Options for importing states from other tools (DESIGN.md "File formats").
struct ImportOptions {
  char up = 'z';       ///< which axis of the file points up: x, y or z
  double scale = 1.0;  ///< multiply coordinates by this (e.g. 0.01 for centimetres)
  bool place = false;  ///< recentre on the table and rest the lowest node on it
};

/// Binary little-endian PLY: `double x y z vx vy vz mass` per vertex, faces, comments
/// `grid ROWS COLS` and `rest_spacing DX DY`. Bit-exact round trip; written atomically.
void save_state(const std::filesystem::path& path, const ClothState& state);
std::string state_to_ply(const ClothState& state);

/// Reads a state: our PLY, any PLY/OBJ triangle mesh, or a particle-grid text file
/// (`i j x y z [ignored…]` rows, `.txt`). Files without velocities or masses get zero
/// velocities and `total_mass` spread evenly. Throws InputError naming the file and line.
ClothState load_state(const std::filesystem::path& path, const ImportOptions& options,
                      double total_mass, double thickness);

/// Largest relative stretch |l − l0| / l0 over the structural links of a grid state.
double max_structural_strain(const ClothState& state);

}  // namespace clothloop
