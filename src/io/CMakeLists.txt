add_library(cascade_io STATIC points_csv.cpp pairs_csv.cpp)
target_link_libraries(cascade_io PUBLIC cascade_dem)
