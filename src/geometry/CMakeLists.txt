find_package(tinyobjloader CONFIG REQUIRED)
add_library(cascade_geometry STATIC mesh.cpp shapes.cpp mesh_files.cpp)
target_link_libraries(cascade_geometry PUBLIC cascade_core PRIVATE tinyobjloader::tinyobjloader_double)
