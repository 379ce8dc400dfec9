add_library(cascade_narrowphase STATIC triangle_distance.cpp)
cascade_lane_kernel_sources(triangle_distance.cpp)
target_link_libraries(cascade_narrowphase PUBLIC cascade_geometry)
target_compile_options(cascade_narrowphase PRIVATE -ffp-contract=off)  # the SIMD twin rounds like the scalar code
# triangle_distance.cpp includes triangle_batches.inl once per SIMD target from core/.
target_include_directories(cascade_narrowphase PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
