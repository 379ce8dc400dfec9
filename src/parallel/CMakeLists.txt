# Processes of a run: MPI domain decomposition when MPI is found (CASCADE_MPI), one process
# otherwise. The DEM sees only the Halo interface (include/cascade/dem/halo.hpp).
if(CASCADE_MPI)
  add_library(cascade_parallel STATIC mpi_halo.cpp)
  target_link_libraries(cascade_parallel PUBLIC cascade_dem PRIVATE MPI::MPI_CXX)
  target_compile_definitions(cascade_parallel PUBLIC CASCADE_HAVE_MPI=1)
else()
  add_library(cascade_parallel STATIC no_mpi.cpp)
  target_link_libraries(cascade_parallel PUBLIC cascade_dem)
endif()
