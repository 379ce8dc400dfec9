# The GPU backend (docs/gpu.md). Every build has cascade_gpu: it says whether the GPU can run and
# why not. With CASCADE_CUDA it also holds the CUDA launches of cuda/ (the per-element bodies
# they launch are the layers' own, grid/grid_bodies.hpp and dem/dem_bodies.hpp, tested on the host in
# every build).
add_library(cascade_gpu STATIC gpu_backend.cpp host_emulation.cpp)
target_link_libraries(cascade_gpu PUBLIC cascade_grid cascade_dem cascade_models)
if(CASCADE_CUDA)
  target_sources(cascade_gpu PRIVATE cuda/device_query.cu cuda/device_grid.cu cuda/device_dem.cu cuda/device_spring_mass.cu
                             cuda/device_sph.cu cuda/device_fire.cu)
  target_compile_definitions(cascade_gpu PUBLIC CASCADE_CUDA=1)
  set_target_properties(cascade_gpu PROPERTIES CUDA_STANDARD 17)
  # C++17 (CMake 3.25 knows no CUDA20 dialect for nvcc): the headers the .cu files include keep
  # to it. No multiply-add the source does not write, as -ffp-contract=off on the host: the device's
  # arithmetic is then the bodies' own, as the CPU runs them. Device lambdas: launch() of
  # device_mirror.cuh runs a body on every index.
  target_compile_options(cascade_gpu PRIVATE $<$<COMPILE_LANGUAGE:CUDA>:--fmad=false --extended-lambda -Xcompiler=-Wall>)
  target_link_libraries(cascade_gpu PUBLIC CUDA::cudart_static)  # no libcudart.so needed where the binary runs
endif()
