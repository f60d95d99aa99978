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
catch_discover_tests(granosim_tests PROPERTIES TIMEOUT 600)
