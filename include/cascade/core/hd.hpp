#pragma once
/// \file CASCADE_HD marks a function that runs on the host and on a CUDA device: the per-element
/// bodies of the GPU kernels (grid/grid_bodies.hpp, ...) are plain inline functions with it, so that
/// the CPU build compiles and tests the same bodies the .cu launches run (ctest label gpu-host;
/// docs/gpu.md). Empty unless nvcc compiles the file.

#if defined(__CUDACC__)
#define CASCADE_HD __host__ __device__
#else
#define CASCADE_HD
#endif
