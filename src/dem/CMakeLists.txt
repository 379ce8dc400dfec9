add_library(cascade_dem STATIC contact_law.cpp dem_public.cpp mesh_public.cpp dem_system.cpp dem_rebuild.cpp dem_forces.cpp dem_integrate.cpp dem_state.cpp dem_flow.cpp mesh_system.cpp mesh_contacts.cpp sphere_body_contacts.cpp generators.cpp tiled_packing.cpp wall_motion.cpp particle_flow.cpp)
cascade_lane_kernel_sources(dem_forces.cpp dem_integrate.cpp)
target_link_libraries(cascade_dem PUBLIC cascade_grid cascade_narrowphase)
# contact_batch_targets.hpp includes contact_batch.inl once per SIMD target from core/.
target_include_directories(cascade_dem PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
