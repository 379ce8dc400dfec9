# The benchmark drivers behind `cascade bench` (and reused by the micro benchmarks and tests).
add_library(cascade_bench STATIC point_sets.cpp peers.cpp grid_bench.cpp sphere_bench.cpp dem_bench.cpp
            triangle_pairs.cpp narrowphase_bench.cpp mesh_bench.cpp model_bench.cpp render_bench.cpp
            frame_bench.cpp)
target_include_directories(cascade_bench PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cascade_bench PUBLIC cascade)
if(nanoflann_FOUND)
  target_compile_definitions(cascade_bench PRIVATE CASCADE_HAVE_NANOFLANN=1)
  target_link_libraries(cascade_bench PRIVATE nanoflann::nanoflann)
else()
  message(STATUS "nanoflann not found: `cascade bench grid` runs without the KD-tree peer")
  target_compile_definitions(cascade_bench PRIVATE CASCADE_HAVE_NANOFLANN=0)
endif()

if(fcl_FOUND)
  target_compile_definitions(cascade_bench PUBLIC CASCADE_HAVE_FCL=1)
  target_link_libraries(cascade_bench PUBLIC fcl)
else()
  message(STATUS "FCL not found: `cascade bench narrowphase` runs without it")
  target_compile_definitions(cascade_bench PUBLIC CASCADE_HAVE_FCL=0)
endif()

if(CASCADE_BUILD_BENCHMARKS)
  find_package(benchmark CONFIG REQUIRED)
  add_executable(micro_grid micro_grid.cpp)
  target_link_libraries(micro_grid PRIVATE cascade_bench benchmark::benchmark)
endif()

# The grid on the CUDA device against every CPU core (scripts/gpu-check): CUDA builds only.
if(CASCADE_CUDA)
  add_executable(cascade_gpu_bench gpu_grid_bench.cpp)
  target_link_libraries(cascade_gpu_bench PRIVATE cascade)
endif()
