// tests/helpers.h: procedural meshes and access to ../shared/data for the tests.
#pragma once

#include <meshsal/mesh.h>

#include <catch2/catch.hpp>

#include <cstdlib>
#include <fstream>
#include <string>

namespace meshsal::test {

/// ../shared/data (or $MESHSAL_SHARED_DATA); "" when absent.
std::string shared_data();

/// Path of a mesh in ../shared/data/meshes, or "" (the caller skips) when it is absent.
std::string shared_mesh(const std::string& name);

/// The mesh bundled in the repository (data/bunny.obj).
std::string bundled_mesh();

/// Folder for temporary files of this test run (created on first use).
std::string temp_dir();

/// Path of the built executable `name` (meshsal-describe, ...).
std::string app(const std::string& name);

/// Runs a shell command, returns its exit status (0..255), stdout captured in `out` if given.
int run_command(const std::string& cmd, std::string* out = nullptr);

/// Unit sphere, icosahedron subdivided `levels` times (10·4^levels + 2 vertices).
Mesh icosphere(int levels, double radius = 1.0);

/// A flat n x n grid of squares (2 triangles each) in the z = 0 plane, side `size`.
Mesh plane_grid(int n, double size = 1.0);

/// Two spheres joined by a thin cylinder along x, a shape with an obvious part structure.
Mesh dumbbell(int levels);

/// Applies p -> s·R·p + t with a random rotation (seeded), returns the transformed copy.
Mesh transformed(const Mesh& m, unsigned seed, double scale, const Vec3& translation);

/// Writes `text` to a file.
void write_text(const std::string& path, const std::string& text);

}  // namespace meshsal::test

/// Skips the rest of a test case when ../shared/data lacks a file, saying so.
#define MESHSAL_REQUIRE_DATA(path_expr)                                              \
  do {                                                                                \
    if ((path_expr).empty()) {                                                        \
      WARN("SKIPPED: ../shared/data (or a file in it) is absent, test not run");     \
      return;                                                                         \
    }                                                                                 \
  } while (0)
