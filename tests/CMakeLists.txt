find_package(Catch2 2.13 REQUIRED)
include(Catch)

# GRANOSIM_TEST_GLOB narrows the test sources for development builds (default: all).
set(GRANOSIM_TEST_GLOB "test_*.cpp" CACHE STRING "Test sources to build (glob in tests/)")
file(GLOB TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${GRANOSIM_TEST_GLOB})
list(APPEND TEST_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
add_executable(granosim_tests ${TEST_SOURCES})
target_link_libraries(granosim_tests PRIVATE granosim_io Catch2::Catch2)
target_compile_definitions(granosim_tests PRIVATE
  GRANOSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  GRANOSIM_BINARY="$<TARGET_FILE:granosim>")
add_dependencies(granosim_tests granosim)
# --warn NoTests: a CTest entry whose name matches no test case fails instead of passing
# with nothing run (a ';' in a test name splits it into two such entries; a name starting
# with '-' reads as an option).
catch_discover_tests(granosim_tests EXTRA_ARGS --warn NoTests PROPERTIES TIMEOUT 600)
