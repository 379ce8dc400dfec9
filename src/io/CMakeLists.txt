find_package(tomlplusplus CONFIG REQUIRED)
find_package(ZLIB REQUIRED)
add_library(cascade_io STATIC points_csv.cpp pairs_csv.cpp triangle_pairs_csv.cpp scene.cpp particles_scene.cpp walls_scene.cpp flow_scene.cpp model_scene.cpp world_scene.cpp contact_output.cpp coarse_grain.cpp dem_output.cpp
            checkpoints.cpp model_output.cpp frame_reader.cpp vtk_xml.cpp)
target_link_libraries(cascade_io PUBLIC cascade_world)
target_link_libraries(cascade_io PRIVATE tomlplusplus::tomlplusplus ZLIB::ZLIB)
