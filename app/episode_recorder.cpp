#include "app/episode_recorder.h"

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "app/hdf5_library.h"
#include "clothloop/core/files.h"

namespace clothloop::app {
namespace {

constexpr double kNone = NAN;  // a missing value in a float series (no action, not normalised)
constexpr unsigned kTruncate = 0x0002u;  // hdf5.h's H5F_ACC_TRUNC, whose macro calls the library

/// Throws if an HDF5 call failed (they return a negative id or status).
hid_t checked(hid_t result, const char* what) {
  if (result < 0) throw std::runtime_error(std::string("HDF5: cannot ") + what);
  return result;
}

/// An HDF5 handle closed with its own close function when it goes out of scope.
class Handle {
 public:
  Handle(hid_t id, herr_t (*close)(hid_t), const char* what) : id_(checked(id, what)), close_(close) {}
  ~Handle() { close_(id_); }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  operator hid_t() const { return id_; }  // NOLINT(google-explicit-constructor): used as the id it wraps

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

/// Creation properties of datasets and groups without modification times, which HDF5 stores
/// by default: the same episode then gives the same file, byte for byte.
hid_t untimed(hid_t property_class) {
  const hid_t properties = checked(hdf5().Pcreate(property_class), "create properties");
  checked(hdf5().Pset_obj_track_times(properties, false), "turn off time tracking");
  return properties;
}

hid_t create_group(hid_t location, const char* name) {
  const Handle properties(untimed(hdf5().group_create), hdf5().Pclose, "create group properties");
  return checked(hdf5().Gcreate2(location, name, H5P_DEFAULT, properties, H5P_DEFAULT), name);
}

void write_array(hid_t location, const std::string& name, hid_t type, const std::vector<hsize_t>& dims,
                 const void* data) {
  const Handle space(hdf5().Screate_simple(int(dims.size()), dims.data(), nullptr), hdf5().Sclose, "create a dataspace");
  const Handle properties(untimed(hdf5().dataset_create), hdf5().Pclose, "create dataset properties");
  const Handle set(hdf5().Dcreate2(location, name.c_str(), type, space, H5P_DEFAULT, properties, H5P_DEFAULT), hdf5().Dclose,
                   ("create " + name).c_str());
  if (!dims.empty() && dims[0] == 0) return;  // nothing to write (an empty series)
  checked(hdf5().Dwrite(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), ("write " + name).c_str());
}

void write_series(hid_t location, const std::string& name, const std::vector<double>& values, hsize_t columns = 1) {
  std::vector<hsize_t> dims{values.size() / columns};
  if (columns > 1) dims.push_back(columns);
  write_array(location, name, hdf5().native_double, dims, values.data());
}

void write_series(hid_t location, const std::string& name, const std::vector<int>& values) {
  write_array(location, name, hdf5().native_int, {values.size()}, values.data());
}

void write_attribute(hid_t location, const char* name, const std::string& value) {
  const Handle type(hdf5().Tcopy(hdf5().c_string), hdf5().Tclose, "copy the string type");
  checked(hdf5().Tset_size(type, H5T_VARIABLE), "make a string type");
  checked(hdf5().Tset_cset(type, H5T_CSET_UTF8), "make a string type");
  const Handle space(hdf5().Screate(H5S_SCALAR), hdf5().Sclose, "create a dataspace");
  const Handle attribute(hdf5().Acreate2(location, name, type, space, H5P_DEFAULT, H5P_DEFAULT), hdf5().Aclose, name);
  const char* text = value.c_str();
  checked(hdf5().Awrite(attribute, type, &text), name);
}

void write_attribute(hid_t location, const char* name, double value) {
  const Handle space(hdf5().Screate(H5S_SCALAR), hdf5().Sclose, "create a dataspace");
  const Handle attribute(hdf5().Acreate2(location, name, hdf5().native_double, space, H5P_DEFAULT, H5P_DEFAULT), hdf5().Aclose,
                         name);
  checked(hdf5().Awrite(attribute, hdf5().native_double, &value), name);
}

/// A dataset that grows by one row (along its first axis) per iteration, chunked by row and
/// compressed (shuffle + deflate), so images cost little and nothing is held in memory.
class GrowingDataset {
 public:
  GrowingDataset(hid_t file, const char* name, hid_t type, std::vector<hsize_t> row_shape)
      : type_(type), row_(std::move(row_shape)) {
    std::vector<hsize_t> dims{0}, max_dims{H5S_UNLIMITED}, chunk{1};
    for (hsize_t n : row_) dims.push_back(n), max_dims.push_back(n), chunk.push_back(n);
    const Handle space(hdf5().Screate_simple(int(dims.size()), dims.data(), max_dims.data()), hdf5().Sclose,
                       "create a dataspace");
    const Handle properties(untimed(hdf5().dataset_create), hdf5().Pclose, "create dataset properties");
    checked(hdf5().Pset_chunk(properties, int(chunk.size()), chunk.data()), "set a chunk size");
    checked(hdf5().Pset_shuffle(properties), "set the shuffle filter");
    checked(hdf5().Pset_deflate(properties, 1), "set deflate compression");
    set_ = checked(hdf5().Dcreate2(file, name, type, space, H5P_DEFAULT, properties, H5P_DEFAULT), name);
  }
  ~GrowingDataset() { hdf5().Dclose(set_); }
  GrowingDataset(const GrowingDataset&) = delete;
  GrowingDataset& operator=(const GrowingDataset&) = delete;

  void append(const void* row) {
    std::vector<hsize_t> dims{rows_ + 1}, start{rows_}, count{1};
    for (hsize_t n : row_) dims.push_back(n), start.push_back(0), count.push_back(n);
    checked(hdf5().Dset_extent(set_, dims.data()), "extend a dataset");
    const Handle file_space(hdf5().Dget_space(set_), hdf5().Sclose, "get a dataspace");
    checked(hdf5().Sselect_hyperslab(file_space, H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr),
            "select a row");
    const Handle row_space(hdf5().Screate_simple(int(count.size()), count.data(), nullptr), hdf5().Sclose,
                           "create a dataspace");
    checked(hdf5().Dwrite(set_, type_, row_space, file_space, H5P_DEFAULT, row), "append a row");
    ++rows_;
  }

 private:
  hid_t set_ = -1, type_;
  std::vector<hsize_t> row_;
  hsize_t rows_ = 0;
};

void append_pair(std::vector<double>& to, const Eigen::Vector2d& v) { to.push_back(v.x()), to.push_back(v.y()); }

}  // namespace

/// The open file and the series collected until finish() (small: a few numbers per iteration).
struct EpisodeRecorder::File {
  std::filesystem::path path, temporary;
  hid_t id = -1;
  Camera camera;
  std::unique_ptr<GrowingDataset> depth, rgb, mask, positions;
  size_t nodes = 0;
  std::vector<int> iteration, wrinkle_rank, intersecting_pairs, settled;
  std::vector<double> global_raw, global_normalised, local_raw, local_normalised, coverage_raw, coverage_normalised;
  std::vector<double> coverage_mesh, sim_time_s, max_strain;
  std::vector<double> grasp_px, grasp_xy, direction, distance_m, force_n, lift_m, executed_distance_m,
      grasp_travel_m, grasp_error_m;

  ~File() {
    if (id >= 0) hdf5().Fclose(id);
  }
};

EpisodeRecorder::EpisodeRecorder(const std::filesystem::path& path, const Camera& camera, const RecordingInfo& info)
    : file_(std::make_unique<File>()) {
  hdf5().Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors become exceptions, not stderr dumps
  File& f = *file_;
  f.path = path;
  f.temporary = temporary_beside(path);
  f.camera = camera;
  f.id = hdf5().Fcreate(f.temporary.c_str(), kTruncate, H5P_DEFAULT, H5P_DEFAULT);
  if (f.id < 0) throw std::runtime_error("cannot create " + f.temporary.string());
  write_attribute(f.id, "format", "clothloop episode");
  write_attribute(f.id, "format_version", 1.0);
  write_attribute(f.id, "method", info.method);
  write_attribute(f.id, "scene", info.scene_source);
  write_attribute(f.id, "seed", std::to_string(info.seed));  // a string: 64-bit seeds do not fit a double
  const hsize_t h = hsize_t(camera.height), w = hsize_t(camera.width);
  f.depth = std::make_unique<GrowingDataset>(f.id, "depth", hdf5().native_float, std::vector<hsize_t>{h, w});
  f.rgb = std::make_unique<GrowingDataset>(f.id, "rgb", hdf5().native_uint8, std::vector<hsize_t>{h, w, 3});
  f.mask = std::make_unique<GrowingDataset>(f.id, "mask", hdf5().native_uint8, std::vector<hsize_t>{h, w});
}

EpisodeRecorder::~EpisodeRecorder() = default;

void EpisodeRecorder::add(const cv::Mat1f& depth_m, const cv::Mat3b& bgr, const cv::Mat1b& mask,
                          const ClothState& state, const EpisodeRecord& record) {
  File& f = *file_;
  const cv::Size size(f.camera.width, f.camera.height);
  if (depth_m.size() != size || bgr.size() != size || mask.size() != size)
    throw std::logic_error("EpisodeRecorder::add: an image is not the camera's size");
  cv::Mat1f depth = depth_m.clone();
  depth.setTo(0.0f, depth != depth);  // NaN (no reading) as 0, as the Python observations
  f.depth->append(depth.ptr<float>());
  cv::Mat3b rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  f.rgb->append(rgb.ptr<unsigned char>());
  const cv::Mat1b cloth = mask / 255;
  f.mask->append(cloth.ptr<unsigned char>());

  if (!f.positions) {  // the mesh is known at the first row: its faces once, a positions dataset
    f.nodes = state.size();
    f.positions = std::make_unique<GrowingDataset>(f.id, "positions", hdf5().native_double,
                                                   std::vector<hsize_t>{f.nodes, 3});
    std::vector<int> faces;
    for (const auto& face : state.mesh.faces) faces.insert(faces.end(), {face[0], face[1], face[2]});
    write_array(f.id, "faces", hdf5().native_int, {state.mesh.faces.size(), 3}, faces.data());
  }
  if (state.size() != f.nodes) throw std::logic_error("EpisodeRecorder::add: the cloth changed its node count");
  std::vector<double> xyz;
  xyz.reserve(3 * f.nodes);
  for (const auto& p : state.mesh.positions) xyz.insert(xyz.end(), {p.x(), p.y(), p.z()});
  f.positions->append(xyz.data());

  const Flatness& flat = record.flatness;
  f.iteration.push_back(record.iteration);
  f.global_raw.push_back(flat.global.raw);
  f.global_normalised.push_back(flat.global.normalised.value_or(kNone));
  f.local_raw.push_back(flat.local ? flat.local->raw : kNone);
  f.local_normalised.push_back(flat.local ? flat.local->normalised.value_or(kNone) : kNone);
  f.coverage_raw.push_back(flat.coverage.raw);
  f.coverage_normalised.push_back(flat.coverage.normalised.value_or(kNone));
  f.coverage_mesh.push_back(record.coverage_mesh);
  f.sim_time_s.push_back(record.sim_time_s);
  f.intersecting_pairs.push_back(record.state.intersecting_triangle_pairs);
  f.max_strain.push_back(record.state.max_strain);
  f.settled.push_back(record.settled ? int(*record.settled) : -1);

  const Eigen::Vector2d none(kNone, kNone);
  const Action* a = record.action ? &record.action->action : nullptr;
  append_pair(f.grasp_px, a ? a->grasp_px : none);
  append_pair(f.grasp_xy, a ? a->grasp_xy : none);
  append_pair(f.direction, a ? a->direction : none);
  f.distance_m.push_back(a ? a->distance : kNone);
  f.force_n.push_back(a ? a->force : kNone);
  f.lift_m.push_back(a && a->lift ? *a->lift : kNone);
  f.wrinkle_rank.push_back(a ? a->wrinkle_rank : -1);
  f.executed_distance_m.push_back(record.drag_distance_m.value_or(kNone));
  append_pair(f.grasp_travel_m, record.outcome ? record.outcome->grasp_travel : none);
  f.grasp_error_m.push_back(record.outcome ? record.outcome->grasp_error_m.value_or(kNone) : kNone);
}

void EpisodeRecorder::finish(const std::string& halt_reason) {
  File& f = *file_;
  write_attribute(f.id, "halt_reason", halt_reason);
  write_series(f.id, "iteration", f.iteration);
  write_series(f.id, "coverage_mesh", f.coverage_mesh);
  write_series(f.id, "sim_time_s", f.sim_time_s);
  write_series(f.id, "settled", f.settled);

  const Handle flatness(create_group(f.id, "flatness"), hdf5().Gclose,
                        "create group flatness");
  write_series(flatness, "global_raw", f.global_raw);
  write_series(flatness, "global_normalised", f.global_normalised);
  write_series(flatness, "local_raw", f.local_raw);
  write_series(flatness, "local_normalised", f.local_normalised);
  write_series(flatness, "coverage_raw", f.coverage_raw);
  write_series(flatness, "coverage_normalised", f.coverage_normalised);

  const Handle action(create_group(f.id, "action"), hdf5().Gclose,
                      "create group action");
  write_series(action, "grasp_px", f.grasp_px, 2);
  write_series(action, "grasp_xy", f.grasp_xy, 2);
  write_series(action, "direction", f.direction, 2);
  write_series(action, "distance_m", f.distance_m);
  write_series(action, "force_n", f.force_n);
  write_series(action, "lift_m", f.lift_m);
  write_series(action, "wrinkle_rank", f.wrinkle_rank);
  write_series(action, "executed_distance_m", f.executed_distance_m);
  write_series(action, "grasp_travel_m", f.grasp_travel_m, 2);
  write_series(action, "grasp_error_m", f.grasp_error_m);

  const Handle state(create_group(f.id, "state"), hdf5().Gclose,
                     "create group state");
  write_series(state, "intersecting_triangle_pairs", f.intersecting_pairs);
  write_series(state, "max_strain", f.max_strain);

  const Handle camera(create_group(f.id, "camera"), hdf5().Gclose,
                      "create group camera");
  const Camera& c = f.camera;
  const double K[9] = {c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1};
  write_array(camera, "K", hdf5().native_double, {3, 3}, K);
  const Eigen::Matrix<double, 4, 4, Eigen::RowMajor> X_WC = c.camera_to_world.matrix();
  write_array(camera, "X_WC", hdf5().native_double, {4, 4}, X_WC.data());

  f.depth.reset(), f.rgb.reset(), f.mask.reset(), f.positions.reset();
  const herr_t closed = hdf5().Fclose(f.id);
  f.id = -1;
  if (closed < 0) throw std::runtime_error("cannot write " + f.temporary.string());
  commit_temporary(f.temporary, f.path);
}

}  // namespace clothloop::app
