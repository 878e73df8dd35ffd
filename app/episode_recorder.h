// Episodes as data (`--record`, issue 14): one HDF5 file per episode, `episode.h5` in its
// folder, holding what the camera saw, the simulated state, the pulls and the flatness of every
// iteration, the layout learning pipelines for cloth read (docs/flattening.md "Recorded
// episodes"; readable with h5py). Iteration t's row of every dataset is the observation before
// pull t; the last row is the state the episode halted in (its action fields are NaN).
#pragma once

#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "app/episode_log.h"
#include "clothloop/core/camera.h"
#include "clothloop/sim/cloth_state.h"

namespace clothloop::app {

/// What an episode recording says of itself (root attributes).
struct RecordingInfo {
  std::string method;          ///< planner method
  std::string scene_source;    ///< the scene file (or "<default scene>")
  std::uint64_t seed = 0;      ///< sim.seed
};

/// Writes one episode's recording. Rows are appended as the episode runs, into a temporary
/// beside `path` (so memory stays flat however long the episode); finish() closes it and moves
/// it into place, so a killed run leaves no partial episode.h5 (the next run in that folder
/// removes the temporary).
class EpisodeRecorder {
 public:
  EpisodeRecorder(const std::filesystem::path& path, const Camera& camera, const RecordingInfo& info);
  ~EpisodeRecorder();
  EpisodeRecorder(const EpisodeRecorder&) = delete;
  EpisodeRecorder& operator=(const EpisodeRecorder&) = delete;

  /// One iteration: the sensor's depth (m, NaN = no reading; stored as 0), the RGB picture
  /// (BGR, as OpenCV holds it; stored as RGB), perception's cloth mask, the simulated state
  /// before the pull, and its log record (flatness, action, executed drag, outcome).
  void add(const cv::Mat1f& depth_m, const cv::Mat3b& bgr, const cv::Mat1b& mask, const ClothState& state,
           const EpisodeRecord& record);

  /// Writes the per-iteration series and the halt reason, closes the file and moves it to `path`.
  void finish(const std::string& halt_reason);

 private:
  struct File;
  std::unique_ptr<File> file_;
};

}  // namespace clothloop::app
