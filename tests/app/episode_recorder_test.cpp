// `--record` (issue 14): episode.h5 holds, row by row, what the episode's log, images and
// states hold; read back here with the HDF5 C library as any reader would.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <vector>

#include "clothloop/sim/cloth_state.h"
#include "support/run_command.h"
#include "support/temp_dir.h"

namespace clothloop {
namespace {

namespace fs = std::filesystem;
using testing::run_clothloop;

/// A dataset of `file` read whole as doubles or ints, with its dimensions.
template <typename T>
std::vector<T> read_dataset(hid_t file, const char* name, std::vector<hsize_t>& dims) {
  const hid_t set = H5Dopen2(file, name, H5P_DEFAULT);
  EXPECT_GE(set, 0) << name;
  if (set < 0) return {};
  const hid_t space = H5Dget_space(set);
  dims.assign(size_t(H5Sget_simple_extent_ndims(space)), 0);
  H5Sget_simple_extent_dims(space, dims.data(), nullptr);
  size_t count = 1;
  for (hsize_t n : dims) count *= n;
  std::vector<T> values(count);
  const hid_t type = std::is_same_v<T, double>   ? H5T_NATIVE_DOUBLE
                     : std::is_same_v<T, float> ? H5T_NATIVE_FLOAT
                     : std::is_same_v<T, int>   ? H5T_NATIVE_INT
                                                : H5T_NATIVE_UINT8;
  if (count > 0) {
    EXPECT_GE(H5Dread(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), 0) << name;
  }
  H5Sclose(space);
  H5Dclose(set);
  return values;
}

std::vector<nlohmann::json> read_log(const fs::path& path) {
  std::vector<nlohmann::json> log;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) log.push_back(nlohmann::json::parse(line));
  return log;
}

TEST(RecordedEpisode, HoldsTheLogTheImagesAndTheStatesRowByRow) {
  const fs::path dir = testing::scratch_dir();
  testing::write_text(dir / "scene.yaml",
                      "cloth: {resolution: [12, 12], size: [0.3, 0.3]}\n"
                      "camera: {width: 160, height: 120, fx: 131.25, fy: 131.25, distance: 0.5}\n"
                      "sim: {settle_max_time: 0.5}\nplanner: {max_iterations: 2}\n");
  const std::string scene = (dir / "scene.yaml").string(), state = (dir / "crumpled.ply").string();
  // Seed 3: a crumple the planner pulls twice (seed 2's lands flat since the fabric's shear).
  ASSERT_EQ(run_clothloop("crumple --scene " + scene + " --drops 1 --seed 3 --out " + state).exit_code, 0);
  const fs::path out = dir / "episode";
  const auto run = run_clothloop("flatten --scene " + scene + " --state " + state + " --record --images --out " +
                                 out.string());
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const auto log = read_log(out / "log.jsonl");
  const hsize_t rows = log.size();
  ASSERT_GE(rows, 2u);

  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t file = H5Fopen((out / "episode.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  std::vector<hsize_t> dims;

  // Images: one per row, the camera's size; the depth is the iteration's depth image (which
  // --images writes in whole millimetres), 0 where it has no reading, and the mask is 0/1.
  const auto depth = read_dataset<float>(file, "depth", dims);
  EXPECT_EQ(dims, (std::vector<hsize_t>{rows, 120, 160}));
  const auto rgb = read_dataset<unsigned char>(file, "rgb", dims);
  EXPECT_EQ(dims, (std::vector<hsize_t>{rows, 120, 160, 3}));
  const auto mask = read_dataset<unsigned char>(file, "mask", dims);
  EXPECT_EQ(dims, (std::vector<hsize_t>{rows, 120, 160}));
  for (hsize_t t = 0; t < rows; ++t) {
    char name[32];
    std::snprintf(name, sizeof name, "depth_%03d.png", int(t));
    const cv::Mat png = cv::imread((out / name).string(), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(png.empty()) << name;
    int compared = 0;
    for (int v = 0; v < 120; ++v)
      for (int u = 0; u < 160; ++u) {
        const float recorded = depth[(t * 120 + hsize_t(v)) * 160 + hsize_t(u)];
        const double png_m = png.at<std::uint16_t>(v, u) / 1000.0;
        if (png_m == 0) {
          EXPECT_EQ(recorded, 0.0f);
        } else {
          EXPECT_NEAR(recorded, png_m, 0.0006);
          ++compared;
        }
      }
    EXPECT_GT(compared, 120 * 160 / 2) << name;
  }
  int cloth = 0;
  for (unsigned char m : mask) {
    EXPECT_LE(m, 1);
    cloth += m;
  }
  EXPECT_GT(cloth, 0);

  // The states: the first row is the initial state, bit for bit; faces once.
  const ClothState initial = load_state(state, ImportOptions{}, 0.1, 0.002);  // our PLY: mass and thickness unused
  const auto positions = read_dataset<double>(file, "positions", dims);
  ASSERT_EQ(dims, (std::vector<hsize_t>{rows, initial.size(), 3}));
  for (size_t i = 0; i < initial.size(); ++i)
    for (int k = 0; k < 3; ++k) EXPECT_EQ(positions[3 * i + size_t(k)], initial.mesh.positions[i][k]);
  const auto faces = read_dataset<int>(file, "faces", dims);
  ASSERT_EQ(dims, (std::vector<hsize_t>{initial.mesh.faces.size(), 3}));
  EXPECT_EQ(faces[3], initial.mesh.faces[1][0]);

  // The series equal the log's values; the halting row has no action.
  const auto global = read_dataset<double>(file, "flatness/global_raw", dims);
  const auto distance = read_dataset<double>(file, "action/distance_m", dims);
  const auto executed = read_dataset<double>(file, "action/executed_distance_m", dims);
  const auto sim_time = read_dataset<double>(file, "sim_time_s", dims);
  ASSERT_EQ(dims, std::vector<hsize_t>{rows});
  for (hsize_t t = 0; t < rows; ++t) {
    const auto& r = log[t];
    EXPECT_EQ(global[t], r["flatness"]["global"]["raw"].get<double>()) << t;
    EXPECT_EQ(sim_time[t], r["sim_time_s"].get<double>()) << t;
    if (r["action"].is_object()) {
      EXPECT_EQ(distance[t], r["action"]["distance_m"].get<double>()) << t;
      EXPECT_EQ(executed[t], r["drag_distance_m"].get<double>()) << t;
    } else {
      EXPECT_TRUE(std::isnan(distance[t])) << t;
    }
  }
  EXPECT_TRUE(std::isnan(distance[rows - 1]));
  const auto K = read_dataset<double>(file, "camera/K", dims);
  EXPECT_EQ(dims, (std::vector<hsize_t>{3, 3}));
  EXPECT_EQ(K[0], 131.25);
  H5Fclose(file);
  // Nothing but the finished file is left: no temporary beside it.
  for (const auto& entry : fs::directory_iterator(out))
    EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
}

}  // namespace
}  // namespace clothloop
