find_package(ZLIB REQUIRED)
add_library(cascade_render STATIC renderer.cpp surface.cpp)
target_link_libraries(cascade_render PUBLIC cascade_grid PRIVATE ZLIB::ZLIB)
