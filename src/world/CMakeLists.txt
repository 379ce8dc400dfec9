# The world of particle groups on one clock (include/cascade/world/world.hpp): spheres, mesh
# bodies and walls (dem), and an SPH fluid (models) that the spheres move through.
add_library(cascade_world STATIC world.cpp)
target_link_libraries(cascade_world PUBLIC cascade_dem cascade_models)
