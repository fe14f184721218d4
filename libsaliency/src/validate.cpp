#include <meshsal/error.h>
#include <meshsal/properties.h>
#include <meshsal/validate.h>

#include <cmath>
#include <vector>

namespace meshsal {
namespace {

[[noreturn]] void refuse(const std::string& stage, const char* property, const std::string& what) {
  throw InputError(stage + ": input's " + property + " " + what + " (run the stage that writes it again)");
}

// Ids of one property: >= 0, and the distinct ones exactly 0..k-1 (k <= n). Returns k.
template <class P>
int check_ids(const Mesh& mesh, const P& p, const std::string& stage) {
  const auto h = props::require(mesh, p, stage);
  const std::size_t n = mesh.n_vertices();
  std::vector<char> used(n, 0);
  for (auto v : mesh.vertices()) {
    const int id = mesh.property(h, v);
    if (id < 0 || static_cast<std::size_t>(id) >= n)
      refuse(stage, p.name, "is " + std::to_string(id) + " at vertex " + std::to_string(v.idx()) +
                               " (ids run from 0 to fewer than the " + std::to_string(n) + " vertices)");
    used[id] = 1;
  }
  std::size_t k = 0;
  while (k < n && used[k]) ++k;
  for (std::size_t i = k; i < n; ++i)
    if (used[i])
      refuse(stage, p.name, "skips id " + std::to_string(k) + " but uses " + std::to_string(i) +
                               " (ids must be contiguous from 0)");
  return static_cast<int>(k);
}

}  // namespace

void validate_descriptors(const Mesh& mesh, const std::string& stage) {
  const auto h = props::require(mesh, props::zernike, stage);
  if (mesh.n_vertices() == 0) return;
  const std::size_t dim = mesh.property(h, Mesh::VertexHandle(0)).size();
  if (dim == 0 || dim > 1024)
    refuse(stage, props::zernike.name, "has " + std::to_string(dim) + " values at vertex 0 (expected 1 to 1024)");
  for (auto v : mesh.vertices()) {
    const std::vector<float>& d = mesh.property(h, v);
    if (d.size() != dim)
      refuse(stage, props::zernike.name, "has " + std::to_string(d.size()) + " values at vertex " +
                                             std::to_string(v.idx()) + ", " + std::to_string(dim) + " at vertex 0");
    for (float x : d)
      if (!std::isfinite(x)) refuse(stage, props::zernike.name, "is not finite at vertex " + std::to_string(v.idx()));
  }
}

void validate_segments(const Mesh& mesh, const std::string& stage) { check_ids(mesh, props::segment, stage); }

void validate_patches(const Mesh& mesh, const std::string& stage) {
  const int k = check_ids(mesh, props::patch, stage);
  const auto hs = props::find(mesh, props::segment);
  if (!hs) return;
  const auto hp = props::require(mesh, props::patch, stage);
  std::vector<int> segment_of(static_cast<std::size_t>(k), -1);
  for (auto v : mesh.vertices()) {
    const int p = mesh.property(hp, v), s = mesh.property(*hs, v);
    if (segment_of[p] < 0) segment_of[p] = s;
    if (segment_of[p] != s)
      refuse(stage, props::patch.name, "puts patch " + std::to_string(p) + " in segments " +
                                           std::to_string(segment_of[p]) + " and " + std::to_string(s) +
                                           " (at vertex " + std::to_string(v.idx()) + "; a patch lies inside one segment)");
  }
}

void validate_map(const Mesh& mesh, const char* property_name, const std::string& stage) {
  OpenMesh::VPropHandleT<float> h;
  if (!mesh.get_property_handle(h, property_name))
    throw MissingPropertyError(stage + ": input lacks vertex property '" + property_name + "' (float)",
                               property_name, "");
  for (auto v : mesh.vertices())
    if (!std::isfinite(mesh.property(h, v)))
      refuse(stage, property_name, "is not finite at vertex " + std::to_string(v.idx()));
}

void validate_stage_inputs(const Mesh& mesh, const std::string& stage) {
  // First whether everything is there (a missing property names the stage to run first, the
  // latest of the pipeline first), then what the values are.
  if (stage == "segment") {
    validate_descriptors(mesh, stage);
  } else if (stage == "saliency") {
    props::require(mesh, props::zernike, stage);
    props::require(mesh, props::segment, stage);
    props::require(mesh, props::patch, stage);
    validate_descriptors(mesh, stage);
    validate_segments(mesh, stage);
    validate_patches(mesh, stage);
  } else if (stage == "smooth") {
    props::require(mesh, props::saliency_foreground, stage);
    props::require(mesh, props::patch, stage);
    validate_patches(mesh, stage);
    validate_map(mesh, props::saliency_foreground.name, stage);
  } else if (stage == "fusion") {
    props::require(mesh, props::zernike, stage);
    props::require(mesh, props::patch, stage);
    props::require(mesh, props::saliency_foreground, stage);
    // the chain's map: kept aside by an earlier fusion, else the smooth stage's
    const bool again = props::find(mesh, props::saliency_chain) && !run_record(mesh, "fusion").empty();
    if (!again) props::require(mesh, props::saliency, stage);
    validate_descriptors(mesh, stage);
    validate_patches(mesh, stage);
    validate_map(mesh, props::saliency_foreground.name, stage);
    validate_map(mesh, again ? props::saliency_chain.name : props::saliency.name, stage);
  } else if (stage == "prior" || stage == "render" || stage == "eval") {
    props::require(mesh, props::saliency, stage);
    validate_map(mesh, props::saliency.name, stage);
  } else {
    throw OptionError("validate_stage_inputs: unknown stage '" + stage + "'");
  }
}

}  // namespace meshsal
