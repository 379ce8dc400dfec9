find_package(GTest CONFIG REQUIRED)
include(GoogleTest)

# GoogleTest's header and the standard library's, parsed once for every test program (one
# precompiled header, test_core's, reused by the programs that link what test_core links: GCC
# takes it only where the same macros are defined): parsing them was half of a small test file's
# compile time, and CI compiles the tests twice (release, sanitizers; docs/benchmarks.md "CI").
function(cascade_test_pch name)
  target_compile_options(${name} PRIVATE -Winvalid-pch)  # say so if a program cannot use it
  if(name STREQUAL "test_core")
    target_precompile_headers(${name} PRIVATE <gtest/gtest.h> <algorithm> <array> <cmath> <cstdint>
                              <cstring> <filesystem> <fstream> <map> <memory> <numbers> <span>
                              <sstream> <string> <vector>)
  else()
    target_precompile_headers(${name} REUSE_FROM test_core)
  endif()
endfunction()

# One executable per layer, mirroring src/. Every test is labelled "unit" (fast, run under the
# sanitizers too) or "validation" (long, run in the release build only).
function(cascade_unit_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE cascade cascade_bench GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  cascade_test_pch(${name})
  gtest_discover_tests(${name} PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
endfunction()

cascade_unit_test(test_core core/test_parallel.cpp core/test_random.cpp)
cascade_unit_test(test_grid grid/test_simd_targets.cpp grid/test_uniform_grid.cpp grid/test_neighbor_pairs.cpp grid/test_multilevel_grid.cpp
                 grid/test_neighbor_list.cpp grid/test_box_bins.cpp)
cascade_unit_test(test_dem dem/test_impacts.cpp dem/test_friction.cpp dem/test_mesh_bodies.cpp dem/test_contact_model.cpp dem/test_sphere_body.cpp dem/test_generators.cpp
                  dem/test_wall_motion.cpp dem/test_particle_flow.cpp dem/test_cohesion.cpp
                  dem/test_jkr.cpp dem/test_energy_ledger.cpp dem/test_simd_targets.cpp world/test_spheres_in_fluid.cpp)
cascade_lane_kernel_sources(dem/test_contact_model.cpp)  # the contact laws in every lane type
cascade_unit_test(test_models models/test_sph.cpp models/test_spring_mass.cpp models/test_probes.cpp
                  models/test_fire.cpp models/test_vortex.cpp models/test_simd_targets.cpp)
# The ThreadSanitizer build (preset tsan) has only these suites: the ones that run threads.
if(CASCADE_TSAN)
  return()
endif()
cascade_unit_test(test_io io/test_points_csv.cpp io/test_pairs_csv.cpp io/test_scene.cpp io/test_mesh_scene.cpp
                  io/test_triangle_pairs_csv.cpp io/test_model_scene.cpp io/test_dem_checkpoint.cpp
                  io/test_malformed_inputs.cpp io/test_contact_output.cpp io/test_coarse_grain.cpp
                  io/test_vtk_frames.cpp)
target_compile_definitions(test_io PRIVATE CASCADE_SCENES="${PROJECT_SOURCE_DIR}/scenes")
# The GPU kernels' per-element bodies on the host (docs/gpu.md): every build runs them, GPU or not
# (but the ThreadSanitizer one above: they start no threads).
add_executable(test_gpu_host gpu/test_grid_bodies.cpp gpu/test_dem_bodies.cpp gpu/test_spring_mass_bodies.cpp
                             gpu/test_sph_bodies.cpp gpu/test_fire_bodies.cpp)
target_link_libraries(test_gpu_host PRIVATE cascade GTest::gtest_main)
target_include_directories(test_gpu_host PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# One ctest entry (discovered tests cannot carry two labels in CMake 3.25).
add_test(NAME gpu_host.bodies COMMAND test_gpu_host)
set_tests_properties(gpu_host.bodies PROPERTIES LABELS "unit;gpu-host")
# On the device itself: only in a CUDA build (scripts/gpu-check); skipped without a device.
if(CASCADE_CUDA)
  add_executable(test_gpu_device gpu/test_device_grid.cpp gpu/test_device_dem.cpp gpu/test_device_spring_mass.cpp
                                 gpu/test_device_sph.cpp gpu/test_device_fire.cpp)
  target_link_libraries(test_gpu_device PRIVATE cascade GTest::gtest_main)
  target_include_directories(test_gpu_device PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  gtest_discover_tests(test_gpu_device PROPERTIES LABELS gpu DISCOVERY_TIMEOUT 60)
endif()
cascade_unit_test(test_geometry geometry/test_mesh.cpp)
cascade_unit_test(test_narrowphase narrowphase/test_triangle_distance.cpp)
cascade_unit_test(test_render render/test_renderer.cpp)
find_package(ZLIB REQUIRED)
target_link_libraries(test_render PRIVATE ZLIB::ZLIB)
# Separate binary: it replaces global operator new to count allocations.
cascade_unit_test(test_allocation test_allocation.cpp)

# The command line, end to end, against the built binary; in a cross build (scripts/test-aarch64)
# through a wrapper that runs it under the emulator, as ctest runs the test programs.
if(CMAKE_CROSSCOMPILING_EMULATOR)
  list(JOIN CMAKE_CROSSCOMPILING_EMULATOR " " cascade_emulator)
  set(cascade_cli_command "${PROJECT_BINARY_DIR}/cascade-emulated")
  file(GENERATE OUTPUT "${cascade_cli_command}"
       CONTENT "#!/bin/sh\nexec ${cascade_emulator} \"$<TARGET_FILE:cascade_cli>\" \"$@\"\n"
       FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
else()
  set(cascade_cli_command "$<TARGET_FILE:cascade_cli>")
endif()
cascade_unit_test(test_cli app/test_cli.cpp)
target_compile_definitions(test_cli PRIVATE CASCADE_BINARY="${cascade_cli_command}"
                           CASCADE_HAVE_NANOFLANN=$<BOOL:${nanoflann_FOUND}>)
add_dependencies(test_cli cascade_cli)
find_package(EXPAT REQUIRED)
cascade_unit_test(test_run app/test_run.cpp)
target_compile_definitions(test_run PRIVATE CASCADE_BINARY="${cascade_cli_command}"
                           CASCADE_SCENES="${PROJECT_SOURCE_DIR}/scenes")
target_link_libraries(test_run PRIVATE EXPAT::EXPAT)
add_dependencies(test_run cascade_cli)

# Every VTK file a run writes, read back by VTK's own reader (Debian's python3-vtk9, installed
# by scripts/bootstrap: the system Python, whatever python3 comes first on the PATH).
find_program(CASCADE_SYSTEM_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
add_test(NAME vtk.readers_open_every_output
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/io/vtk_outputs.sh ${cascade_cli_command} ${PROJECT_SOURCE_DIR}/scenes
                 ${CASCADE_SYSTEM_PYTHON})
set_tests_properties(vtk.readers_open_every_output PROPERTIES LABELS unit TIMEOUT 600)

# The Python module (python/): pytest against the command line and brute force, in Debian's
# system Python, importing the package from this build.
if(CASCADE_PYTHON)
  add_test(NAME python.module COMMAND ${CASCADE_SYSTEM_PYTHON} -m pytest -q -p no:cacheprovider
                                      ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(python.module PROPERTIES LABELS "unit;python" TIMEOUT 600
                       ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;CASCADE_BINARY=$<TARGET_FILE:cascade_cli>;CASCADE_SCENES=${PROJECT_SOURCE_DIR}/scenes")
endif()

# Layering: no layer includes a higher one (core → grid → io → app).
add_test(NAME layering COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR}
         -P ${CMAKE_CURRENT_SOURCE_DIR}/layering.cmake)
set_tests_properties(layering PROPERTIES LABELS unit)

# Validation (release build only): the command-line benchmark on 20,000 points checks that
# the grid, brute force, nanoflann and the simple cell list count the same pairs, on uniform
# and clustered points; it exits non-zero when they disagree.
foreach(distribution uniform clustered)
  add_test(NAME validation.grid_peers_agree_${distribution}
           COMMAND cascade_cli bench grid --n 20000 --repeat 1 --distribution ${distribution} --json)
  set_tests_properties(validation.grid_peers_agree_${distribution} PROPERTIES LABELS validation
                       PASS_REGULAR_EXPRESSION "\"pairs_agree\": true")
endforeach()

# The validation executables run in the release build only: the sanitizer build does not build
# them (it runs the unit label).
if(CASCADE_SANITIZE)
  return()
endif()

# Validation: the exact triangle distance against FCL on a million random pairs.
if(fcl_FOUND)
  add_executable(test_against_fcl narrowphase/test_against_fcl.cpp)
  target_link_libraries(test_against_fcl PRIVATE cascade cascade_bench GTest::gtest_main)
  target_include_directories(test_against_fcl PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  cascade_test_pch(test_against_fcl)
  gtest_discover_tests(test_against_fcl TEST_PREFIX validation. PROPERTIES LABELS validation DISCOVERY_TIMEOUT 60)
endif()

# Validation: the SPH hydrostatic tank and the dam break (scenes/sph-dam-break.toml).
add_executable(test_model_validation models/test_model_validation.cpp world/test_fluid_validation.cpp)
target_link_libraries(test_model_validation PRIVATE cascade GTest::gtest_main)
target_include_directories(test_model_validation PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(test_model_validation PRIVATE CASCADE_BINARY="${cascade_cli_command}"
                           CASCADE_SCENES="${PROJECT_SOURCE_DIR}/scenes" CASCADE_BUILD_DIR="${CMAKE_CURRENT_BINARY_DIR}")
add_dependencies(test_model_validation cascade_cli)
gtest_discover_tests(test_model_validation TEST_PREFIX validation. PROPERTIES LABELS validation DISCOVERY_TIMEOUT 60)

# Validation: the settling pile run long enough to settle (0.2 s): no particle leaves the closed
# box (the run stops with an error if one does), no NaN, no blow-up.
add_test(NAME validation.settling_pile_stays_in_the_box
         COMMAND cascade_cli run ${PROJECT_SOURCE_DIR}/scenes/settling_pile.toml --steps 20000
                 --out ${CMAKE_CURRENT_BINARY_DIR}/validation_pile)
set_tests_properties(validation.settling_pile_stays_in_the_box PROPERTIES LABELS validation)

# The MPI domain decomposition (docs/parallel.md) against one process, on 2 and 4 processes.
if(CASCADE_MPI)
  find_program(MPIEXEC_BIN NAMES mpirun mpiexec REQUIRED)
  add_executable(test_mpi parallel/test_mpi.cpp)
  target_link_libraries(test_mpi PRIVATE cascade cascade_bench GTest::gtest MPI::MPI_CXX)
  target_compile_definitions(test_mpi PRIVATE CASCADE_SCENES="${PROJECT_SOURCE_DIR}/scenes")
  foreach(np 2 4)
    add_test(NAME mpi.side_by_side_np${np}
             COMMAND ${MPIEXEC_BIN} --allow-run-as-root --oversubscribe -np ${np} -x OMP_NUM_THREADS=1
                     $<TARGET_FILE:test_mpi>)
    set_tests_properties(mpi.side_by_side_np${np} PROPERTIES LABELS unit TIMEOUT 600)
  endforeach()
  add_test(NAME mpi.cli_processes
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/parallel/cli_processes.sh $<TARGET_FILE:cascade_cli>
                   ${PROJECT_SOURCE_DIR}/scenes ${MPIEXEC_BIN} ${CASCADE_SYSTEM_PYTHON})
  set_tests_properties(mpi.cli_processes PROPERTIES LABELS unit TIMEOUT 600)
endif()
