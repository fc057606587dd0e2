cmake_minimum_required(VERSION 3.25)
# FindHDF5 needs the C language enabled (docs/model.md §6).
project(millsim VERSION 0.2.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(MILLSIM_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(MILLSIM_TESTS "Build the doctest suites" ON)

add_compile_options(-Wall -Wextra -Wpedantic)
if(MILLSIM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(GSL REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)

configure_file(core/version.hpp.in ${CMAKE_BINARY_DIR}/generated/millsim/version.hpp)

# The folders are the architecture (docs/architecture.md): core <- engines; core <- io <- run
# <- {compare, app}. Each target sees only the folders it depends on: its include root holds a
# link to its own folder, and a target's dependents inherit the roots of what it links.
function(millsim_folder target folder)
  set(root ${CMAKE_BINARY_DIR}/include_roots/${folder})
  file(MAKE_DIRECTORY ${root})
  file(CREATE_LINK ${CMAKE_SOURCE_DIR}/${folder} ${root}/${folder} SYMBOLIC)
  target_include_directories(${target} PUBLIC ${root})
endfunction()

add_library(millsim_version INTERFACE)
target_include_directories(millsim_version INTERFACE ${CMAKE_BINARY_DIR}/generated)
add_custom_target(millsim_commit ALL
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DOUT=${CMAKE_BINARY_DIR}/generated/millsim/commit.hpp
          -P ${CMAKE_SOURCE_DIR}/cmake/commit.cmake
  BYPRODUCTS ${CMAKE_BINARY_DIR}/generated/millsim/commit.hpp
  COMMENT "millsim: the source's git commit")
add_dependencies(millsim_version millsim_commit)

# core: the scene, the vial, placement, the impact record and the Engine interface. It knows
# nothing of either engine (docs/model.md §6).
add_library(millsim_core core/scene.cpp core/scene_loader.cpp core/vial_motion.cpp core/placement.cpp core/tallies.cpp
  core/loop_copy.cpp)
millsim_folder(millsim_core core)
target_link_libraries(millsim_core PUBLIC Eigen3::Eigen GSL::gsl tomlplusplus::tomlplusplus)

# Each engine depends only on core.
add_library(millsim_soft soft_sphere/soft_engine.cpp soft_sphere/ball_state.cpp soft_sphere/pair_lists.cpp soft_sphere/pair_kernels.cpp
            soft_sphere/thread_partition.cpp soft_sphere/neighbor_list.cpp soft_sphere/integrator.cpp)
millsim_folder(millsim_soft soft_sphere)
target_link_libraries(millsim_soft PUBLIC millsim_core)

add_library(millsim_event event_driven/predict.cpp event_driven/event_engine.cpp event_driven/jar_walls.cpp event_driven/cell_grid.cpp
  event_driven/neighbour_scan.cpp)
millsim_folder(millsim_event event_driven)
target_link_libraries(millsim_event PUBLIC millsim_core GSL::gsl)

# The factory beside the engines: the only place that knows every engine.
add_library(millsim_engines engines/make_engine.cpp)
millsim_folder(millsim_engines engines)
target_link_libraries(millsim_engines PUBLIC millsim_core PRIVATE millsim_soft millsim_event)

# io: the files (run, checkpoint, study table, XDMF, JSON). HDF5 stays inside it.
add_library(millsim_io io/h5_util.cpp io/run_file.cpp io/checkpoint_file.cpp io/table_file.cpp io/vial_mesh.cpp
  io/xdmf.cpp io/json.cpp)
millsim_folder(millsim_io io)
target_link_libraries(millsim_io PUBLIC millsim_core PRIVATE ${HDF5_C_LIBRARIES})
target_include_directories(millsim_io PRIVATE ${HDF5_C_INCLUDE_DIRS})
target_compile_definitions(millsim_io PRIVATE ${HDF5_C_DEFINITIONS})

# run: the driver, its observers, the typed summary and the session.
add_library(millsim_run run/run_summary.cpp run/driver.cpp run/run_description.cpp run/session.cpp run/tally_observer.cpp
  run/series_observer.cpp run/frames_observer.cpp run/guards.cpp run/progress_observer.cpp run/run_file_observer.cpp)
millsim_folder(millsim_run run)
target_link_libraries(millsim_run PUBLIC millsim_io PRIVATE millsim_version)

# compare depends on the Engine interface and its factory, never on an engine's insides.
add_library(millsim_compare compare/fits.cpp compare/study.cpp compare/runner.cpp compare/report.cpp compare/command.cpp
  compare/plots.cpp compare/tradeoff.cpp)
millsim_folder(millsim_compare compare)
target_link_libraries(millsim_compare PUBLIC millsim_run millsim_engines GSL::gsl PRIVATE millsim_version)

# Optional MPI build of `millsim compare`: one shard of the study per rank.
option(MILLSIM_MPI "Build millsim-mpi (needs OpenMPI)" ON)
if(MILLSIM_MPI)
  find_package(MPI COMPONENTS C QUIET)
endif()
if(MILLSIM_MPI AND MPI_C_FOUND)
  add_executable(millsim-mpi app/mpi_main.cpp)
  millsim_folder(millsim-mpi app)
  target_link_libraries(millsim-mpi PRIVATE millsim_compare millsim_version CLI11::CLI11 MPI::MPI_C)
  message(STATUS "millsim-mpi: MPI found, building the MPI compare")
else()
  message(STATUS "millsim-mpi: MPI not found or disabled, not built")
endif()

add_executable(millsim app/main.cpp app/bench.cpp app/inspect.cpp)
millsim_folder(millsim app)
target_link_libraries(millsim PRIVATE millsim_compare millsim_engines millsim_version CLI11::CLI11)

# The helper scripts (figures, render) are found relative to the executable: installed, in
# <prefix>/share/millsim/scripts; in the build tree, through this link.
file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/share/millsim)
file(CREATE_LINK ${CMAKE_SOURCE_DIR}/scripts ${CMAKE_BINARY_DIR}/share/millsim/scripts SYMBOLIC)
file(CREATE_LINK ${CMAKE_SOURCE_DIR}/configs ${CMAKE_BINARY_DIR}/share/millsim/configs SYMBOLIC)
install(TARGETS millsim RUNTIME DESTINATION bin)
install(DIRECTORY scripts/ DESTINATION share/millsim/scripts USE_SOURCE_PERMISSIONS)
install(DIRECTORY configs/ DESTINATION share/millsim/configs)
install(FILES LICENSE CITATION.cff README.md DESTINATION share/doc/millsim)

if(MILLSIM_TESTS)
  enable_testing()
  find_package(doctest REQUIRED)
  include(doctest)
  add_executable(millsim_tests
    tests/main.cpp
    tests/core/test_vial_motion.cpp tests/core/test_sin_cos.cpp tests/core/test_scene_loader.cpp tests/core/test_placement.cpp
    tests/core/test_tallies.cpp tests/io/test_run_file.cpp tests/io/test_frames.cpp tests/io/test_impact_fields.cpp
    tests/run/test_observers.cpp
    tests/soft_sphere/test_contact_law.cpp tests/soft_sphere/test_contact_pool.cpp tests/soft_sphere/test_integrator.cpp tests/soft_sphere/test_neighbor_list.cpp tests/soft_sphere/test_pair_kernels.cpp tests/soft_sphere/test_soft_parts.cpp tests/soft_sphere/test_soft_engine.cpp
    tests/event_driven/test_collision.cpp tests/event_driven/test_predict.cpp tests/event_driven/test_event_engine.cpp
    tests/event_driven/test_neighbour_scan.cpp tests/event_driven/test_cell_grid.cpp
    tests/event_driven/test_scheduler.cpp tests/event_driven/test_tc_rule.cpp tests/event_driven/test_jar_walls.cpp tests/soft_sphere/test_kernels_avx2.cpp
    tests/cross/test_cross_engine.cpp tests/cross/test_extremes.cpp tests/compare/test_fits.cpp tests/compare/test_study.cpp
    tests/compare/test_tradeoff.cpp tests/cross/test_checkpoint.cpp tests/cross/test_golden.cpp tests/cross/test_planetary.cpp tests/cross/test_mixer.cpp tests/core/test_cavity.cpp tests/cross/test_jar_shapes.cpp)
  # The suites test the engines' insides too: they see every folder.
  target_link_libraries(millsim_tests PRIVATE millsim_compare millsim_engines millsim_soft millsim_event millsim_version
    doctest::doctest ${HDF5_C_LIBRARIES})
  target_include_directories(millsim_tests PRIVATE ${HDF5_C_INCLUDE_DIRS} ${CMAKE_SOURCE_DIR}/tests)
  target_compile_definitions(millsim_tests PRIVATE MILLSIM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  # Each test file is a doctest suite named after its place in the tree ("unit/core/tallies");
  # the long physics runs are in "slow/..." suites. ADD_LABELS makes the suite a ctest label:
  # ctest -L unit, ctest -L slow, ctest -L cli, ctest -L fuzz (labels are matched as regexes).
  doctest_discover_tests(millsim_tests WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} ADD_LABELS 1)

  # End to end: the CLI as a user calls it, and the file read back by h5py.
  add_test(NAME cli.run_writes_h5_readable_by_h5py
    COMMAND ${CMAKE_SOURCE_DIR}/tests/cli/run_and_read.sh $<TARGET_FILE:millsim> ${CMAKE_BINARY_DIR}/cli_out)
  if(TARGET millsim-mpi)
    add_test(NAME cli.mpi_compare_equals_single_machine
      COMMAND ${CMAKE_SOURCE_DIR}/tests/cli/mpi_compare.sh $<TARGET_FILE:millsim> $<TARGET_FILE:millsim-mpi> ${CMAKE_BINARY_DIR}/cli_out)
  endif()
  add_test(NAME cli.frames_xdmf_and_render
    COMMAND ${CMAKE_SOURCE_DIR}/tests/cli/frames_render.sh $<TARGET_FILE:millsim> ${CMAKE_BINARY_DIR}/cli_out)
  add_test(NAME cli.sigint_sigterm_stop_with_summary
    COMMAND ${CMAKE_SOURCE_DIR}/tests/cli/interrupt.sh $<TARGET_FILE:millsim> ${CMAKE_BINARY_DIR}/cli_out)
  add_test(NAME cli.sigkill_and_resume_bit_identical
    COMMAND ${CMAKE_SOURCE_DIR}/tests/cli/kill_resume.sh $<TARGET_FILE:millsim> ${CMAKE_BINARY_DIR}/cli_out)
  if(MILLSIM_SANITIZE)  # the sanitizer build runs 10-50x slower: one kill per engine, shorter runs
    set_tests_properties(cli.sigkill_and_resume_bit_identical PROPERTIES ENVIRONMENT "MILLSIM_KILL_TRIALS=1;MILLSIM_KILL_LIGHT=1")
  endif()
  # 24 kills aimed at the frame writes, spread over an event run with frames every 0.005 s.
  add_test(NAME cli.sigkill_during_frames_resumes_bit_identical
    COMMAND ${CMAKE_SOURCE_DIR}/tests/cli/kill_frames.sh $<TARGET_FILE:millsim> ${CMAKE_BINARY_DIR}/cli_out)
  if(MILLSIM_SANITIZE)
    set_tests_properties(cli.sigkill_during_frames_resumes_bit_identical PROPERTIES ENVIRONMENT "MILLSIM_FRAME_KILLS=4")
  endif()
  add_test(NAME cli.compare_killed_resumes_cells_bit_identical
    COMMAND ${CMAKE_SOURCE_DIR}/tests/cli/compare_resume.sh $<TARGET_FILE:millsim> ${CMAKE_BINARY_DIR}/cli_out keep)
  add_test(NAME cli.compare_without_impact_tables_resumes_bit_identical
    COMMAND ${CMAKE_SOURCE_DIR}/tests/cli/compare_resume.sh $<TARGET_FILE:millsim> ${CMAKE_BINARY_DIR}/cli_out drop)
  add_test(NAME cli.full_disk_refused_early_or_stops_cleanly
    COMMAND ${CMAKE_SOURCE_DIR}/tests/cli/disk_full.sh $<TARGET_FILE:millsim> ${CMAKE_BINARY_DIR}/cli_out)
  set_tests_properties(cli.full_disk_refused_early_or_stops_cleanly PROPERTIES SKIP_RETURN_CODE 77)
  add_test(NAME cli.info_check_and_list_scenes
    COMMAND ${CMAKE_SOURCE_DIR}/tests/cli/info_check.sh $<TARGET_FILE:millsim> ${CMAKE_BINARY_DIR}/cli_out)
  add_test(NAME cli.python_reader_installed_with_pip
    COMMAND ${CMAKE_SOURCE_DIR}/tests/cli/python_reader.sh $<TARGET_FILE:millsim> ${CMAKE_BINARY_DIR}/cli_out)
  add_test(NAME cli.installed_copy_runs_and_renders
    COMMAND ${CMAKE_SOURCE_DIR}/tests/cli/install_render.sh ${CMAKE_BINARY_DIR} ${CMAKE_BINARY_DIR}/cli_out)
  add_test(NAME cli.study_figures_by_total_mass
    COMMAND ${CMAKE_SOURCE_DIR}/tests/cli/study_figures.sh $<TARGET_FILE:millsim> ${CMAKE_BINARY_DIR}/cli_out)
  add_test(NAME cli.mill_studies_run_and_draw_their_knobs
    COMMAND ${CMAKE_SOURCE_DIR}/tests/cli/mill_studies.sh $<TARGET_FILE:millsim> ${CMAKE_BINARY_DIR}/cli_out)
  add_test(NAME cli.bad_input_messages
    COMMAND ${CMAKE_SOURCE_DIR}/tests/cli/bad_input.sh $<TARGET_FILE:millsim> ${CMAKE_BINARY_DIR}/cli_out)
  # Every CLI test carries the label "cli" and a time limit: a hung run fails, it does not stall
  # CI (the sanitizer build runs 10-50x slower).
  if(MILLSIM_SANITIZE)
    set(millsim_cli_timeout 900)
  else()
    set(millsim_cli_timeout 300)
  endif()
  get_property(millsim_all_tests DIRECTORY PROPERTY TESTS)
  foreach(t ${millsim_all_tests})
    if(t MATCHES "^cli\\.")
      set_tests_properties(${t} PROPERTIES LABELS cli TIMEOUT ${millsim_cli_timeout})
    endif()
  endforeach()

  # The scene-loader fuzzer (libFuzzer + ASan + UBSan), a clang project of its own built next
  # to this one, run for a bounded time in the suite. Not in the sanitizer build, which checks
  # the same code under GCC's sanitizers.
  option(MILLSIM_FUZZ "Build the scene-loader fuzzer with clang and run it in the suite" ON)
  set(MILLSIM_FUZZ_SECONDS 60 CACHE STRING "How long the suite fuzzes the scene loader [s]")
  find_program(MILLSIM_CLANGXX NAMES clang++-14 clang++)
  if(MILLSIM_FUZZ AND MILLSIM_CLANGXX AND NOT MILLSIM_SANITIZE)
    include(ExternalProject)
    ExternalProject_Add(millsim_fuzz
      SOURCE_DIR ${CMAKE_SOURCE_DIR}/tests/fuzz
      BINARY_DIR ${CMAKE_BINARY_DIR}/fuzz
      CMAKE_ARGS -DCMAKE_CXX_COMPILER=${MILLSIM_CLANGXX} -DMILLSIM_ROOT=${CMAKE_SOURCE_DIR} -DCMAKE_BUILD_TYPE=RelWithDebInfo
      INSTALL_COMMAND ""
      BUILD_ALWAYS ON)
    add_test(NAME fuzz.scene_loader_and_set
      COMMAND ${CMAKE_SOURCE_DIR}/tests/fuzz/run.sh ${CMAKE_BINARY_DIR}/fuzz/fuzz_scene ${CMAKE_SOURCE_DIR}/configs
              ${CMAKE_BINARY_DIR}/fuzz_work ${MILLSIM_FUZZ_SECONDS})
    set_tests_properties(fuzz.scene_loader_and_set PROPERTIES LABELS fuzz TIMEOUT 600)
    message(STATUS "fuzz: ${MILLSIM_CLANGXX} found, building the scene-loader fuzzer")
  elseif(MILLSIM_FUZZ AND NOT MILLSIM_SANITIZE)
    message(WARNING "fuzz: clang++ not found (apt-get install clang libclang-rt-14-dev); the fuzz test is not built")
  endif()
endif()
