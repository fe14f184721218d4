// cholmod_messages.h (private): CHOLMOD prints its warnings and errors with printf, that is to
// stdout, where a meshsal tool may be writing mesh bytes (`meshsal-saliency - -`) or a table
// (`meshsal-eval`). route_cholmod_messages(), called before any CHOLMOD use, sends them to the
// log instead (stderr, at Debug level: every failure they announce is reported by the caller, as
// a SolverError or a logged fallback). Sets SuiteSparse's process-wide printf once.
#pragma once

#include <meshsal/log.h>

#include <SuiteSparse_config.h>

#include <cstdarg>
#include <cstdio>
#include <string>

namespace meshsal::detail {

inline int cholmod_message(const char* format, ...) {
  char buf[512];
  va_list args;
  va_start(args, format);
  const int n = std::vsnprintf(buf, sizeof buf, format, args);
  va_end(args);
  std::string text(buf);
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
  if (!text.empty()) log_debug(text);
  return n;
}

inline void route_cholmod_messages() {
  static const bool routed = [] {
    SuiteSparse_config.printf_func = &cholmod_message;
    return true;
  }();
  (void)routed;
}

}  // namespace meshsal::detail
