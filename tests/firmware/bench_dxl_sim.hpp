#pragma once
// dxl-sim on a pty for the benchmarks that run the firmware over one (bench_tick, bench_console):
// `dxl-sim --ids 1-8 --wire-timing` with its stdout in `out`; `pty` is its first line, empty when
// none came within 3 s (the benchmark then skips with an error). SIGINT at the end.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <chrono>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace snake3::bench {

struct DxlSim {
  pid_t pid = -1;
  std::string pty;
  explicit DxlSim(const std::string& out) {
    std::vector<std::string> argv{DXL_SIM_BIN, "--ids", "1-8", "--wire-timing"};
    std::vector<char*> a;
    for (auto& s : argv) a.push_back(s.data());
    a.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn(&pid, a[0], &fa, nullptr, a.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    for (int i = 0; i < 300 && pty.empty(); ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      std::ifstream f(out);
      std::getline(f, pty);
    }
  }
  DxlSim(const DxlSim&) = delete;
  DxlSim& operator=(const DxlSim&) = delete;
  ~DxlSim() {
    if (pid > 0) {
      kill(pid, SIGINT);
      waitpid(pid, nullptr, 0);
    }
  }
};

}  // namespace snake3::bench
