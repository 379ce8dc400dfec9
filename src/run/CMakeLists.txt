# A run of any scene (include/cascade/run/simulation.hpp): the kinds, their time loop, outputs,
# events and flow — what `cascade run` and the Python module drive.
add_library(cascade_run STATIC simulation.cpp sphere_run.cpp mesh_run.cpp world_run.cpp model_runs.cpp)
target_link_libraries(cascade_run PUBLIC cascade_io cascade_parallel cascade_gpu)
