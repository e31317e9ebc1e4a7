// Starts a project binary as a child process for end-to-end tests: fork,
// stdout and stderr into a log file (read when a test fails), exec. The
// callers own the pid: they wait for its port file, signal and reap it.
#pragma once

#include <fcntl.h>
#include <sys/types.h>
#include <unistd.h>

#include <string>
#include <vector>

namespace scn::testing {

// args[0] is the binary's path. Returns the child's pid (-1 if fork
// failed); a child whose exec fails exits with 127.
inline pid_t SpawnLogged(std::vector<std::string> args, const std::string& log_path) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  return pid;
}

}  // namespace scn::testing
