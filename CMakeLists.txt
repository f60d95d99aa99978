cmake_minimum_required(VERSION 3.18)
project(granosim VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(GRANOSIM_SANITIZE "Build with address and undefined-behaviour sanitizers" OFF)
option(GRANOSIM_TESTS "Build the test suite" ON)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(CGAL REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(CLI11 REQUIRED)
find_package(OpenMP REQUIRED)

# -Wno-restrict: GCC 12 false positive on std::string concatenation at -O3 (GCC PR 105329).
set(GRANOSIM_WARNINGS -Wall -Wextra -Wshadow -Wconversion -Wno-sign-conversion -Wpedantic -Wno-restrict)
add_compile_definitions(GRANOSIM_VERSION="${PROJECT_VERSION}")
option(GRANOSIM_NATIVE "Optimise for the build machine's processor (-march=native)" ON)
if(CMAKE_BUILD_TYPE STREQUAL "Release")
  add_compile_options(-O3)
endif()
# sqrt without errno: an instruction the force loop can vectorise (granosim never reads errno).
add_compile_options(-fno-math-errno)
if(GRANOSIM_NATIVE)
  add_compile_options(-march=native)
endif()
if(GRANOSIM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# core: the simulation library (no YAML, no HDF5). CGAL only in core/sample/delaunay.cpp,
# built on its own: CGAL's usage requirements add -frounding-math, which must not reach the
# rest of the core (it stops GCC from vectorising the force loop).
file(GLOB_RECURSE CORE_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/core/*.cpp)
set(CGAL_SOURCE ${PROJECT_SOURCE_DIR}/core/sample/delaunay.cpp)
list(REMOVE_ITEM CORE_SOURCES ${CGAL_SOURCE})
add_library(granosim_cgal STATIC ${CGAL_SOURCE})
target_include_directories(granosim_cgal PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(granosim_cgal PRIVATE Eigen3::Eigen CGAL::CGAL)
# CGAL headers are not -Wconversion clean: relax only for the one CGAL file.
target_compile_options(granosim_cgal PRIVATE ${GRANOSIM_WARNINGS} -Wno-conversion -Wno-shadow -Wno-pedantic)
add_library(granosim_core STATIC ${CORE_SOURCES})
target_include_directories(granosim_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(granosim_core PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX PRIVATE granosim_cgal)
target_compile_options(granosim_core PRIVATE ${GRANOSIM_WARNINGS})

# io: decks (yaml-cpp), CSV, HDF5 + XDMF, summary.
file(GLOB_RECURSE IO_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/io/*.cpp)
add_library(granosim_io STATIC ${IO_SOURCES})
target_include_directories(granosim_io PUBLIC ${PROJECT_SOURCE_DIR} PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(granosim_io PUBLIC granosim_core yaml-cpp PRIVATE ${HDF5_C_LIBRARIES})
target_compile_options(granosim_io PRIVATE ${GRANOSIM_WARNINGS})

# app: the thin front end.
file(GLOB APP_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/app/*.cpp)
add_executable(granosim ${APP_SOURCES})
target_link_libraries(granosim PRIVATE granosim_io CLI11::CLI11)
target_compile_options(granosim PRIVATE ${GRANOSIM_WARNINGS})

if(GRANOSIM_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
