find_package(ZLIB REQUIRED)
add_library(cascade_render STATIC renderer.cpp)
target_link_libraries(cascade_render PUBLIC cascade_core PRIVATE ZLIB::ZLIB)
