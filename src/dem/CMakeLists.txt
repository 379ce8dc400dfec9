add_library(cascade_dem STATIC contact_law.cpp dem_system.cpp mesh_system.cpp sphere_body_contacts.cpp world.cpp)
target_link_libraries(cascade_dem PUBLIC cascade_grid cascade_narrowphase)
