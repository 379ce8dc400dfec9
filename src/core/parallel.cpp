#include "cascade/core/parallel.hpp"

#include <algorithm>

namespace cascade {

namespace {
int g_threads = 0;  // 0: not set, use OpenMP's default
}

int thread_count() { return g_threads > 0 ? g_threads : std::max(1, omp_get_max_threads()); }

void set_thread_count(int n) { g_threads = std::max(1, n); }

}  // namespace cascade
