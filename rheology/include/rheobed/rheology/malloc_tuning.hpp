// Process-wide allocator settings for programs that solve many small problems (bootstrap replicates).
// Call once at the start of main(); libraries never call it (it changes global state).
//
// Why: each Ceres solve allocates and frees Jacobian-sized buffers. glibc returns freed memory at the top
// of a thread's heap to the kernel (madvise/munmap) once it exceeds the trim threshold, so the next solve
// page-faults it back in: measured here, 1000 bootstrap replicates on 1e4 points took 1.6 s with 6.7 s of
// system time, and 0.31 s with these settings (bench-fits).
#pragma once

#include <malloc.h>

namespace rheobed::rheology {

inline void tune_malloc_for_repeated_solves() {
  mallopt(M_TRIM_THRESHOLD, 256 << 20);  // keep up to 256 MiB of freed memory per heap
  mallopt(M_MMAP_THRESHOLD, 64 << 20);   // serve blocks below 64 MiB from the heap, not fresh mappings
}

}  // namespace rheobed::rheology
