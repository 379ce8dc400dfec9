add_library(cascade_models STATIC particle_set.cpp sorted_neighbors.cpp sph.cpp sph_forces.cpp sph_solids.cpp spring_mass.cpp spring_mass_solids.cpp fire_solids.cpp vortex_solids.cpp fire.cpp vortex.cpp probes.cpp)
cascade_lane_kernel_sources(sph_forces.cpp spring_mass.cpp)
target_link_libraries(cascade_models PUBLIC cascade_grid)
# sph_forces.cpp and spring_mass.cpp include their .inl once per SIMD target from core/.
target_include_directories(cascade_models PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
