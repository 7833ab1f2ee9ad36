#pragma once
// Scheduling priority of the calling thread (Linux: the nice value is per thread, and threads
// inherit their creator's). Raising the nice value (lowering the priority) needs no privilege.

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>

namespace alight {

/// Sets the calling thread's nice value (-20 highest .. 19 lowest priority); false when refused
/// (a value below the current one needs CAP_SYS_NICE), in which case nothing changed.
inline bool set_this_thread_nice(int nice) {
  const auto tid = static_cast<id_t>(::syscall(SYS_gettid));
  return ::setpriority(PRIO_PROCESS, tid, nice) == 0;
}

/// The calling thread's nice value.
inline int this_thread_nice() {
  const auto tid = static_cast<id_t>(::syscall(SYS_gettid));
  errno = 0;
  return ::getpriority(PRIO_PROCESS, tid);  // -1 is a valid value: check errno if it matters
}

}  // namespace alight
