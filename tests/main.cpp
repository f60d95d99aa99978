// The test runner. Like the granosim binary (app/main.cpp), it makes idle OpenMP threads
// sleep after a bounded spin unless the user chose a policy: the in-process runs of the
// tests use every core, and with libgomp's default spin a test's idle threads steal the
// cores that another test process (ctest -j, a build beside it) needs. libgomp reads its
// environment before main(), so the runner starts itself again with it set. Results do
// not depend on it.
#define CATCH_CONFIG_RUNNER
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstdlib>

int main(int argc, char** argv) {
  if (!std::getenv("OMP_WAIT_POLICY") && !std::getenv("GOMP_SPINCOUNT")) {
    setenv("OMP_WAIT_POLICY", "passive", 1);
    setenv("GOMP_SPINCOUNT", "10000", 1);
    execv("/proc/self/exe", argv);  // returns only on failure: go on with libgomp's defaults
  }
  return Catch::Session().run(argc, argv);
}
