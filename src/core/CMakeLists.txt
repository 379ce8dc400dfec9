add_library(cascade_core STATIC atomic_file.cpp balanced_chunks.cpp error.cpp huge_pages.cpp parallel.cpp simd_targets.cpp)
target_include_directories(cascade_core PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(cascade_core PUBLIC cascade_options)
