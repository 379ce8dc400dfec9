#pragma once
/// \file The batched contact law once per SIMD target (contact_batch.inl): ContactKernels<T>.
/// Only the translation unit that calls the kernels includes this (each target costs compile
/// time). Internal to src/dem.

#include "contact_batch.hpp"

#define CASCADE_SIMD_KERNELS "contact_batch.inl"
#include "cascade/core/simd_foreach_target.inl"
