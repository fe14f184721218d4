// hugepages.h: the command-line programs' one process-wide speed setting. glibc's malloc can ask
// the kernel for transparent huge pages (2 MB) for its large blocks (the tunable
// glibc.malloc.hugetlb=1, glibc >= 2.35), but only when the process starts with it in
// GLIBC_TUNABLES. On a machine whose transparent_hugepage mode is "madvise" (Debian's default),
// each 4 KB page a program first touches otherwise costs a page fault, and on these VMs a fault
// costs ~13 µs: the whole job on a 951 K-vertex mesh spends ~2 s in them. So a program calls
// reexec_with_huge_pages first: where the mode is madvise and the user has not set the tunable,
// it runs itself again (the same argv, stdin untouched) with the tunable added. Results are the
// same bits: only where malloc's memory comes from changes. MESHSAL_HUGE_PAGES=0 turns it off,
// and it is off under valgrind; the library itself never does this (a program that links it can
// set the tunable itself).
#pragma once

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>

#if defined(__linux__) && defined(__GLIBC__)
#include <unistd.h>
#endif

namespace meshsal::cli {

inline void reexec_with_huge_pages(char** argv) {
#if defined(__linux__) && defined(__GLIBC__)
  if (std::getenv("MESHSAL_REEXEC")) {  // this is the process run again (or a loop): go on
    unsetenv("MESHSAL_REEXEC");
    return;
  }
  if (const char* off = std::getenv("MESHSAL_HUGE_PAGES"); off && std::strcmp(off, "0") == 0) return;
  // under valgrind the process run again would escape it (children are not traced by default)
  if (const char* pre = std::getenv("LD_PRELOAD"); pre && std::strstr(pre, "vgpreload")) return;
  const char* old = std::getenv("GLIBC_TUNABLES");
  const std::string before = old ? old : "";
  if (before.find("glibc.malloc.hugetlb") != std::string::npos) return;  // the user's choice
  std::string mode;
  std::getline(std::ifstream("/sys/kernel/mm/transparent_hugepage/enabled"), mode);
  if (mode.find("[madvise]") == std::string::npos) return;  // "always" needs nothing, "never" has nothing
  const std::string tunables = before.empty() ? "glibc.malloc.hugetlb=1" : before + ":glibc.malloc.hugetlb=1";
  setenv("GLIBC_TUNABLES", tunables.c_str(), 1);
  setenv("MESHSAL_REEXEC", "1", 1);
  execv("/proc/self/exe", argv);
  // could not run again (no /proc): go on as we are, with the environment as it was
  if (old) setenv("GLIBC_TUNABLES", before.c_str(), 1);
  else unsetenv("GLIBC_TUNABLES");
  unsetenv("MESHSAL_REEXEC");
#else
  (void)argv;
#endif
}

}  // namespace meshsal::cli
