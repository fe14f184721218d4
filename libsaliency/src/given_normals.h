// Library-internal variants of public functions that take the vertex normals
// (geometry.h's vertex_normals(mesh)) from a caller that already has them, so that one stage does
// not compute them several times (the fusion at a million vertices: ~0.1 s a time). Each gives
// the same result as its public form.
#pragma once

#include <meshsal/describe.h>
#include <meshsal/mesh.h>

#include <cstddef>
#include <vector>

namespace meshsal::detail {

/// zernike_descriptors(mesh, options, nullptr, nullptr, samples), `normals` = vertex_normals(mesh).
std::vector<float> zernike_descriptors(const Mesh& mesh, const DescribeOptions& options, std::size_t* samples,
                                       const std::vector<Vec3>& normals);
/// zernike_descriptors_of(mesh, options, only), `normals` = vertex_normals(mesh).
std::vector<float> zernike_descriptors_of(const Mesh& mesh, const DescribeOptions& options,
                                          const std::vector<unsigned char>& only, const std::vector<Vec3>& normals);
/// mean_curvature(mesh) (baselines.h), `normals` = vertex_normals(mesh).
std::vector<double> mean_curvature(const Mesh& mesh, const std::vector<Vec3>& normals);

}  // namespace meshsal::detail
