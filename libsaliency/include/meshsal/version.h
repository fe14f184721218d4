// meshsal/version.h
#pragma once

namespace meshsal {
/// The library's version, "MAJOR.MINOR.PATCH".
const char* version();
}  // namespace meshsal
