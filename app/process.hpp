// Process-wide settings of ppsim, made before anything runs (bench/README.md, "Session 12, the heap on huge
// pages" and "Session 12, OpenMP's idle threads"):
// - the heap on transparent huge pages (configureHeap, below);
// - OpenMP's idle threads sleep instead of spinning: process.cpp sets OMP_WAIT_POLICY=passive, unless the
//   environment sets it, from the executable's .preinit_array, which the dynamic loader runs before any
//   shared library's initializer (libgomp reads the variable in its own). Linked into ppsim only.
#pragma once

namespace ppsim::cli {

// Call first in main, before any thread starts. With glibc on Linux: every thread allocates from the main
// arena, allocations up to 32 MiB come from the heap (none from mmap), the heap is never trimmed, and the
// next 256 MiB of it are marked MADV_HUGEPAGE, so that a study's growing heap (HDF5's objects, the packed
// trajectories) takes a page fault per 2 MiB instead of per 4 KiB. Elsewhere, or with the environment
// variable PPSIM_HEAP=default, it does nothing. Returns whether the huge-page range was set.
bool configureHeap();

}  // namespace ppsim::cli
