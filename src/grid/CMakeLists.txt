add_library(cascade_grid STATIC uniform_grid.cpp multilevel_grid.cpp box_bins.cpp neighbor_list.cpp neighbor_pairs.cpp verlet_list.cpp)
target_link_libraries(cascade_grid PUBLIC cascade_core)
