#include "app/process_pool.h"

#include <spdlog/spdlog.h>
#include <sys/wait.h>

#include <algorithm>
#include <cerrno>
#include <map>

#include "app/common_options.h"
#include "clothloop/sim/simulator.h"

namespace clothloop::app {

namespace {

/// A child's arguments with its share of this process's step threads, so that `parallel`
/// children do not oversubscribe the cores (results do not depend on it).
std::vector<std::string> with_threads(const std::vector<std::string>& args, std::size_t parallel) {
  const int share = std::max(1, step_threads() / int(parallel));
  std::vector<std::string> all{"--threads", std::to_string(share)};
  all.insert(all.end(), args.begin(), args.end());
  return all;
}

}  // namespace

int run_process_pool(const std::vector<ProcessJob>& jobs, int parallel, const ProcessFinished& on_finished) {
  const std::size_t width = std::size_t(std::max(parallel, 1));
  std::map<pid_t, std::size_t> running;  // pid -> job index
  std::size_t next = 0;
  int failures = 0;
  while (next < jobs.size() || !running.empty()) {
    while (next < jobs.size() && running.size() < width) {
      running[start_self(with_threads(jobs[next].args, width))] = next;
      ++next;
    }
    int status = 0;
    const pid_t pid = waitpid(-1, &status, 0);
    if (pid < 0) {
      if (errno == EINTR) continue;
      break;  // no children left to wait for (cannot happen while `running` is non-empty)
    }
    const auto it = running.find(pid);
    if (it == running.end()) continue;  // a child this pool did not start
    const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    if (code != 0) {
      ++failures;
      spdlog::error("{} failed (exit {})", jobs[it->second].label, code);
    }
    const std::size_t job = it->second;
    running.erase(it);
    if (on_finished) on_finished(job, code);
  }
  return failures;
}

}  // namespace clothloop::app
