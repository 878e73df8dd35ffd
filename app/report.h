// report.md of an episode: what was run, how flat the cloth got, where the files are.
#pragma once

#include <filesystem>

#include "app/episode.h"

namespace clothloop::app {

void write_episode_report(const std::filesystem::path& path, const Scene& scene, const EpisodeOptions& options,
                          const EpisodeResult& result);

}  // namespace clothloop::app
