// Running the granosim binary from a test: exit code and combined stdout + stderr.
#pragma once

#include <sys/wait.h>

#include <catch2/catch.hpp>
#include <cstdio>
#include <string>

namespace granosim::test {

struct Cli {
  int code;            // exit status (−1 if killed by a signal)
  std::string output;  // stdout and stderr
};

// A shell command line, its stdout and stderr captured together.
inline Cli run_shell(const std::string& command) {
  const std::string cmd = command + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  REQUIRE(p != nullptr);
  std::string out;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  const int status = pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

inline Cli run_cli(const std::string& args) {
  return run_shell(std::string(GRANOSIM_BINARY) + " " + args);
}

}  // namespace granosim::test
