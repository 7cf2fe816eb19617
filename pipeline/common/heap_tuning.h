// glibc's malloc hands every block over its mmap threshold straight back to the kernel
// when it is freed, and trims the heap's top once 128 KiB of it is free. The networks
// allocate and free tensors of megabytes at every layer, so each step then page-faults
// its working set in again: a quarter of a training step's time went to page faults and
// to zeroing fresh pages before this (perf, label phase, one thread).
#ifndef POSETRANSFER_PIPELINE_COMMON_HEAP_TUNING_H_
#define POSETRANSFER_PIPELINE_COMMON_HEAP_TUNING_H_

namespace posetransfer::pipeline {

/// Keeps freed memory in the process for reuse: blocks up to glibc's largest mmap
/// threshold (32 MiB) come from the heap, and the heap is not trimmed until 1 GiB of it
/// is free. Process-wide and idempotent; the resident size then stays near the peak
/// working set. Explicit environment settings (MALLOC_MMAP_THRESHOLD_,
/// MALLOC_TRIM_THRESHOLD_) win. Does nothing where the C library is not glibc.
void KeepFreedMemoryForReuse();

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_COMMON_HEAP_TUNING_H_
