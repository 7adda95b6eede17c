cmake_minimum_required(VERSION 3.20...3.31)

# The version lives in pyproject.toml alone: scikit-build-core passes it in; a plain CMake build
# (C++ tests and bench without pip) reads it from the file.
if(SKBUILD_PROJECT_NAME)
  project(${SKBUILD_PROJECT_NAME} VERSION ${SKBUILD_PROJECT_VERSION} LANGUAGES CXX)
else()
  file(STRINGS "${CMAKE_CURRENT_SOURCE_DIR}/pyproject.toml" _sensorplan_version_line
       REGEX "^version = \"[0-9]+\\.[0-9]+\\.[0-9]+\"$" LIMIT_COUNT 1)
  string(REGEX REPLACE "^version = \"([^\"]+)\"$" "\\1" _sensorplan_version "${_sensorplan_version_line}")
  if(NOT _sensorplan_version)
    message(FATAL_ERROR "pyproject.toml: no line 'version = \"X.Y.Z\"' to take the version from")
  endif()
  project(sensorplan VERSION ${_sensorplan_version} LANGUAGES CXX)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/pyproject.toml")
endif()

option(SENSORPLAN_BUILD_TESTS "Build the GoogleTest suites (ctest)" ON)
option(SENSORPLAN_BUILD_BENCH "Build the sensorplan_bench binary" ON)
option(SENSORPLAN_BUILD_PYTHON "Build the sensorplan._core Python extension" OFF)
option(SENSORPLAN_USE_OPENMP "Evaluate populations in parallel with OpenMP" ON)
option(SENSORPLAN_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(Dependencies)
include(CompilerWarnings)

# The one library that does all numeric work; the extension, the tests and the bench link it.
add_library(sensorplan_core STATIC
  cpp/src/camera.cpp
  cpp/src/child_process.cpp
  cpp/src/mesh.cpp
  cpp/src/sight_tree.cpp
  cpp/src/features.cpp
  cpp/src/environment.cpp
  cpp/src/scene.cpp
  cpp/src/robot_collision.cpp
  cpp/src/support_bound.cpp
  cpp/src/self_collision.cpp
  cpp/src/pair_map.cpp
  cpp/src/path_collision.cpp
  cpp/src/package_path.cpp
  cpp/src/urdf.cpp
  cpp/src/robot.cpp
  cpp/src/fk.cpp
  cpp/src/ik.cpp
  cpp/src/opw_ik.cpp
  cpp/src/ur_ik.cpp
  cpp/src/closed_form_ik.cpp
  cpp/src/motion.cpp
  cpp/src/planning.cpp
  cpp/src/uncertainty.cpp
  cpp/src/problem.cpp
  cpp/src/random.cpp
  cpp/src/sorting.cpp
  cpp/src/operators.cpp
  cpp/src/nsga2.cpp
  cpp/src/checkpoint.cpp
  cpp/src/problems.cpp
  cpp/src/disk_cache.cpp
)
target_include_directories(sensorplan_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/cpp/include)
# The disk cache's entries hold for the code that computed them (disk_cache.hpp): a SHA-256 of the
# library's sources, recomputed whenever one of them changes (they are configure dependencies).
file(GLOB_RECURSE SENSORPLAN_LIBRARY_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/cpp/src/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/cpp/src/*.hpp
     ${CMAKE_CURRENT_SOURCE_DIR}/cpp/include/*.hpp)
list(SORT SENSORPLAN_LIBRARY_SOURCES)
set(_sensorplan_hashes "")
foreach(_source IN LISTS SENSORPLAN_LIBRARY_SOURCES)
  file(SHA256 ${_source} _hash)
  string(APPEND _sensorplan_hashes "${_hash}")
endforeach()
string(SHA256 SENSORPLAN_SOURCE_HASH "${_sensorplan_hashes}")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${SENSORPLAN_LIBRARY_SOURCES})
configure_file(cpp/source_hash.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/sensorplan/source_hash.hpp @ONLY)
target_include_directories(sensorplan_core PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
set_target_properties(sensorplan_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_link_libraries(sensorplan_core
  PUBLIC Eigen3::Eigen sensorplan::kdl sensorplan::urdfdom fcl assimp::assimp
         ZLIB::ZLIB OpenSSL::Crypto
         $<TARGET_NAME_IF_EXISTS:OpenMP::OpenMP_CXX>)
target_compile_definitions(sensorplan_core PUBLIC
  $<$<BOOL:${SENSORPLAN_USE_OPENMP}>:SENSORPLAN_WITH_OPENMP=1>
  SENSORPLAN_VERSION="${PROJECT_VERSION}")
sensorplan_set_warnings(sensorplan_core)
if(SENSORPLAN_SANITIZE)
  target_compile_options(sensorplan_core PUBLIC -fsanitize=address,undefined -fno-omit-frame-pointer
                                                -fno-sanitize-recover=undefined)
  target_link_options(sensorplan_core PUBLIC -fsanitize=address,undefined)
endif()

if(SENSORPLAN_BUILD_PYTHON)
  find_package(Python 3.11 REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG REQUIRED)
  pybind11_add_module(_core MODULE
    cpp/bindings/module.cpp
    cpp/bindings/errors.cpp
    cpp/bindings/bind_mesh.cpp
    cpp/bindings/bind_features.cpp
    cpp/bindings/bind_environment.cpp
    cpp/bindings/bind_scene.cpp
    cpp/bindings/bind_robot_collision.cpp
    cpp/bindings/bind_robot.cpp
    cpp/bindings/bind_motion.cpp
    cpp/bindings/bind_camera.cpp
    cpp/bindings/bind_uncertainty.cpp
    cpp/bindings/bind_problem.cpp
    cpp/bindings/bind_sorting.cpp
    cpp/bindings/bind_nsga2.cpp
    cpp/bindings/bind_problems.cpp
    cpp/bindings/bind_planning.cpp
  )
  target_link_libraries(_core PRIVATE sensorplan_core)
  sensorplan_set_warnings(_core)
  install(TARGETS _core LIBRARY DESTINATION sensorplan COMPONENT python)
endif()

if(SENSORPLAN_BUILD_TESTS)
  enable_testing()
  set(SENSORPLAN_TEST_AREAS urdf robot fk ik motion camera uncertainty
      closed_form_ik problem random sorting operators nsga2 checkpoint problems
      child_process mesh features environment scene robot_collision planning package_path self_collision pair_map
      support_bound path_collision sight_tree disk_cache ik_fallback)
  include(GoogleTest)
  foreach(area ${SENSORPLAN_TEST_AREAS})
    add_executable(test_${area} tests/cpp/test_${area}.cpp)
    target_link_libraries(test_${area} PRIVATE sensorplan_core GTest::gtest_main)
    target_compile_definitions(test_${area} PRIVATE
      SENSORPLAN_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/python/sensorplan/data")
    sensorplan_set_warnings(test_${area})
    # The disk cache off: every test computes afresh (test_disk_cache turns it on in a directory of its own).
    gtest_discover_tests(test_${area} DISCOVERY_MODE PRE_TEST PROPERTIES ENVIRONMENT "SENSORPLAN_CACHE=off")
  endforeach()
endif()

if(SENSORPLAN_BUILD_BENCH)
  add_executable(sensorplan_bench cpp/bench/sensorplan_bench.cpp)
  target_link_libraries(sensorplan_bench PRIVATE sensorplan_core)
  target_compile_definitions(sensorplan_bench PRIVATE
    SENSORPLAN_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/python/sensorplan/data")
  sensorplan_set_warnings(sensorplan_bench)
endif()
