# The libFuzzer target, built with clang as its own project: the main build may use
# GCC, and libFuzzer needs clang's -fsanitize=fuzzer. Built from the main CMakeLists through
# ExternalProject when clang++ is found; run by tests/fuzz/run.sh for a bounded time.
cmake_minimum_required(VERSION 3.25)
project(millsim_fuzz LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT MILLSIM_ROOT)
  get_filename_component(MILLSIM_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)
endif()
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(tomlplusplus REQUIRED)
set(san -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
add_executable(fuzz_scene fuzz_scene.cpp
  ${MILLSIM_ROOT}/core/scene.cpp ${MILLSIM_ROOT}/core/scene_loader.cpp ${MILLSIM_ROOT}/core/vial_motion.cpp)
target_include_directories(fuzz_scene PRIVATE ${MILLSIM_ROOT})
target_compile_options(fuzz_scene PRIVATE ${san} -Wall -Wextra -g -O1)
target_link_options(fuzz_scene PRIVATE ${san})
target_link_libraries(fuzz_scene PRIVATE Eigen3::Eigen tomlplusplus::tomlplusplus)
