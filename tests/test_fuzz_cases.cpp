// Replays every file that ever crashed or hung a reader (tests/fuzz-cases/<format>/: the first
// corrupted files, then everything scripts/fuzz.sh finds): each must read, or be refused with
// meshsal::InputError, within a time and memory bound (docs/robustness.md), both from a stream
// (as the fuzzers read it) and by its file name (as the tools do); a mesh that reads must be
// consistent (fuzz/mesh_check.h). A `.om` that reads
// must also pass, or be refused by, the checks of every stage that reads one
// (validate_stage_inputs). Each file runs in a child process, so that a crash, an abort or a hang
// fails that file's check, with its name, and the others still run.
#include "helpers.h"
#include "../fuzz/mesh_check.h"

#include <meshsal/error.h>
#include <meshsal/io.h>
#include <meshsal/log.h>
#include <meshsal/validate.h>

#include <dirent.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <iterator>
#include <new>
#include <string>
#include <thread>
#include <vector>

using namespace meshsal;

#if defined(__SANITIZE_ADDRESS__)
#define MESHSAL_UNDER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define MESHSAL_UNDER_ASAN 1
#endif
#endif

namespace {

// The child's exit codes.
constexpr int kRead = 0, kRefused = 10, kOtherError = 11, kOtherException = 12, kUnknown = 13;

std::string cases_dir(const std::string& format) {
  return std::string(MESHSAL_SOURCE_DIR) + "/tests/fuzz-cases/" + format;
}

std::vector<std::string> files_in(const std::string& dir, const std::string& format) {
  std::vector<std::string> out;
  if (DIR* d = opendir(dir.c_str())) {
    while (dirent* e = readdir(d)) {
      const std::string n = e->d_name;
      if (n.size() > format.size() + 1 && n[0] != '.' &&
          n.compare(n.size() - format.size() - 1, std::string::npos, "." + format) == 0)
        out.push_back(n);
    }
    closedir(d);
  }
  std::sort(out.begin(), out.end());
  return out;
}

double env_number(const char* name, double fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::atof(v) : fallback;
}

// In the child: read (and validate), then leave with a code, without running the parent's exit
// handlers (Catch's reporter).
[[noreturn]] void replay(const std::string& path, const std::string& format) {
  set_log_level(LogLevel::Quiet);
  int code = kRead;
  try {
    // as the fuzzers read (the bytes from a stream), then as the tools do (by file name)
    for (int by_name = 0; by_name < 2; ++by_name) {
      Mesh mesh;
      try {
        if (by_name) {
          read_mesh(path, mesh);
        } else {
          std::ifstream in(path, std::ios::binary);
          read_mesh(in, format, mesh);
        }
      } catch (const InputError&) {
        code = kRefused;
        continue;
      }
      fuzz::check_mesh(mesh);  // aborts, naming the fault, on a mesh the stages cannot trust
      if (format == "om") {
        for (const char* stage : {"segment", "saliency", "smooth", "fusion", "prior"}) {
          try {
            validate_stage_inputs(mesh, stage);
          } catch (const InputError&) {
          }
        }
      }
    }
  } catch (const Error& e) {
    std::fprintf(stderr, "%s: meshsal::Error that is not an InputError: %s\n", path.c_str(), e.what());
    code = kOtherError;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: exception that is not a meshsal::Error: %s\n", path.c_str(), e.what());
    code = kOtherException;
  } catch (...) {
    code = kUnknown;
  }
  std::fflush(stderr);
  _exit(code);
}

long rss_mb(pid_t pid) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/statm");
  long size = 0, resident = 0;
  f >> size >> resident;
  return resident * (sysconf(_SC_PAGESIZE) / 1024) / 1024;
}

struct Outcome {
  bool ok = false;
  std::string what;
};

// The lines of a child's output that say what went wrong (sanitizer summaries, assertions, ...),
// or its last line, on one line.
std::string gist(const std::string& log_path) {
  std::ifstream f(log_path);
  std::string line, out;
  while (std::getline(f, line)) {
    if (line.find("ERROR:") != std::string::npos || line.find("SUMMARY:") != std::string::npos ||
        line.find("Assertion") != std::string::npos || line.find("runtime error") != std::string::npos ||
        line.find("terminate called") != std::string::npos || line.find("what():") != std::string::npos ||
        line.find(": meshsal::Error") != std::string::npos || line.find(": exception") != std::string::npos ||
        line.find("inconsistent mesh") != std::string::npos)
      out += (out.empty() ? "" : " | ") + line;
  }
  if (out.size() > 400) out = out.substr(0, 400) + "...";
  return out.empty() ? "" : "; it printed: " + out;
}

// The crash handlers as they were before Catch installed its own (the sanitizers' or the default):
// a child gets them back, so that its crash is reported by ASan or ends it by the signal, instead
// of Catch reporting a failure from inside the child.
constexpr int kCrashSignals[] = {SIGSEGV, SIGBUS, SIGABRT, SIGILL, SIGFPE, SIGTRAP};
struct sigaction g_saved[sizeof kCrashSignals / sizeof kCrashSignals[0]];
const bool g_saved_handlers = [] {
  for (std::size_t i = 0; i < std::size(kCrashSignals); ++i) sigaction(kCrashSignals[i], nullptr, &g_saved[i]);
  return true;
}();

// One allocation beyond the bound ends the child: a reader that trusts a header's count may ask
// for gigabytes, get them as untouched pages (or fail with std::bad_alloc, which it would turn into
// an InputError) and still "refuse" the file; the bound must hold for what it asks, not only for
// what it touches.
std::size_t g_allocation_limit = 0;
[[noreturn]] void allocation_beyond_bound(std::size_t size) {
  char msg[160];
  const int n = size ? std::snprintf(msg, sizeof msg,
                                     "ERROR: an allocation of %zu bytes, beyond the memory bound (%zu MB)\n",
                                     size, g_allocation_limit >> 20)
                     : std::snprintf(msg, sizeof msg,
                                     "ERROR: an allocation failed: beyond the memory bound (%zu MB)\n",
                                     g_allocation_limit >> 20);
  if (n > 0) (void)!write(2, msg, static_cast<std::size_t>(n));
  std::abort();
}
#ifdef MESHSAL_UNDER_ASAN
extern "C" int __sanitizer_install_malloc_and_free_hooks(
    void (*malloc_hook)(const volatile void*, std::size_t), void (*free_hook)(const volatile void*));
void on_malloc(const volatile void*, std::size_t size) {
  if (size > g_allocation_limit) allocation_beyond_bound(size);
}
#endif

void limit_memory(long mb) {
  g_allocation_limit = static_cast<std::size_t>(mb) << 20;
#ifdef MESHSAL_UNDER_ASAN
  // ASan reserves terabytes of address space: no RLIMIT_AS, but its allocator reports every size
  __sanitizer_install_malloc_and_free_hooks(on_malloc, nullptr);
#else
  rlimit lim{};
  lim.rlim_cur = lim.rlim_max = static_cast<rlim_t>(mb + 1024) << 20;  // + the process's own
  setrlimit(RLIMIT_AS, &lim);
  std::set_new_handler([] { allocation_beyond_bound(0); });
#endif
}

// Runs one file in a child; kills it past `seconds` or `mb` of resident memory. The child's output
// goes to `log_path` (OpenMesh's readers print to std::cerr).
Outcome run_case(const std::string& path, const std::string& format, double seconds, long mb,
                 const std::string& log_path) {
  std::cout.flush();
  std::cerr.flush();
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid < 0) return {false, "fork failed: " + std::string(std::strerror(errno))};
  if (pid == 0) {
    for (std::size_t i = 0; g_saved_handlers && i < std::size(kCrashSignals); ++i)
      sigaction(kCrashSignals[i], &g_saved[i], nullptr);
    if (std::FILE* log = std::fopen(log_path.c_str(), "w")) {
      dup2(fileno(log), 1);
      dup2(fileno(log), 2);
    }
    limit_memory(mb);
    replay(path, format);
  }
  const auto start = std::chrono::steady_clock::now();
  long peak = 0;
  int status = 0;
  for (;;) {
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) break;
    const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const long m = rss_mb(pid);
    peak = std::max(peak, m);
    if (t > seconds || m > mb) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      char buf[200];
      if (t > seconds)
        std::snprintf(buf, sizeof buf, "still running after %.0f s (a hang; %ld MB resident)", seconds, peak);
      else
        std::snprintf(buf, sizeof buf, "killed at %ld MB resident after %.1f s (memory not bounded by the file's size)", m, t);
      return {false, buf + gist(log_path)};
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  if (WIFSIGNALED(status))
    return {false, std::string("crashed: signal ") + std::to_string(WTERMSIG(status)) + " (" +
                       strsignal(WTERMSIG(status)) + ")" + gist(log_path)};
  switch (WEXITSTATUS(status)) {
    case kRead: return {true, "read"};
    case kRefused: return {true, "refused with InputError"};
    case kOtherError: return {false, "threw a meshsal::Error that is not an InputError" + gist(log_path)};
    case kOtherException: return {false, "threw an exception that is not a meshsal::Error" + gist(log_path)};
    case kUnknown: return {false, "threw something that is not a std::exception"};
    default:
      return {false, "exited with status " + std::to_string(WEXITSTATUS(status)) + gist(log_path)};
  }
}

void replay_folder(const std::string& format, bool must_have_files) {
  const std::string dir = cases_dir(format);
  const auto files = files_in(dir, format);
  if (must_have_files) REQUIRE(!files.empty());  // the first corrupted files are in the repository
  const double seconds = env_number("MESHSAL_FUZZ_CASE_SECONDS", 5);
  const long mb = static_cast<long>(env_number("MESHSAL_FUZZ_CASE_MB", 1024));
  for (const auto& name : files) {
    const Outcome o = run_case(dir + "/" + name, format, seconds, mb,
                               meshsal::test::temp_dir() + "/" + name + ".log");
    INFO("tests/fuzz-cases/" + format + "/" + name + ": " + o.what);
    CHECK(o.ok);
  }
  SUCCEED("replayed " + std::to_string(files.size()) + " file(s) of " + dir);
}

}  // namespace

TEST_CASE("every .om fuzz case reads or is refused with InputError") { replay_folder("om", true); }
TEST_CASE("every .ply fuzz case reads or is refused with InputError") { replay_folder("ply", true); }
TEST_CASE("every .off fuzz case reads or is refused with InputError") { replay_folder("off", true); }
TEST_CASE("every .obj fuzz case reads or is refused with InputError") { replay_folder("obj", false); }
TEST_CASE("every .stl fuzz case reads or is refused with InputError") { replay_folder("stl", false); }
