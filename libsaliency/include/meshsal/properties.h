// meshsal/properties.h: the `.om` contract, the single source of truth for every property the
// stages exchange (docs/om-contract.md is its table; a test checks that the two agree).
//
// Names carry the `meshsal.` prefix and never the `x:` form (OpenMesh silently drops names whose
// second character is ':'). Types are ones OpenMesh's `.om` format persists: int (int32), float,
// std::vector<float>, std::string (< 64 KB). Ids are int32, contiguous from 0.
#pragma once

#include <meshsal/error.h>
#include <meshsal/mesh.h>

#include <optional>
#include <string>
#include <type_traits>
#include <vector>

namespace meshsal {
namespace props {

enum class Entity { Vertex, Face, Mesh };

/// A property of the contract: its name, entity, value type, who writes it and who needs it.
template <class T, Entity E>
struct Property {
  using value_type = T;
  static constexpr Entity entity = E;
  const char* name;
  const char* type_name;   ///< as documented ("int32", "float", "float[25]", "string")
  const char* written_by;  ///< the stage (executable suffix) that writes it
  const char* needed_by;   ///< stages that refuse to run without it
  const char* meaning;
};

/// Bump when a property changes meaning or type; readers refuse files from a newer format.
inline constexpr int kFormatVersion = 1;

// ---- vertex properties -------------------------------------------------------------------------
inline constexpr Property<int, Entity::Vertex> source_vertex{
    "meshsal.source_vertex", "int32", "read", "(outputs in input order)",
    "index of the input file's vertex this vertex stands for; vertices 0..n_source-1 are the file's "
    "vertices in order, duplicates made at non-manifold spots follow"};
inline constexpr Property<std::vector<float>, Entity::Vertex> zernike{
    "meshsal.zernike", "float[25]", "describe", "segment, saliency",
    "moduli of the Zernike moments (order 8: 25 values) of the vertex's height map"};
inline constexpr Property<int, Entity::Vertex> segment{
    "meshsal.segment", "int32", "segment", "saliency",
    "Ncut segment id, contiguous from 0"};
inline constexpr Property<int, Entity::Vertex> patch{
    "meshsal.patch", "int32", "segment", "saliency, smooth",
    "patch id, contiguous from 0; every patch lies inside one segment"};
inline constexpr Property<float, Entity::Vertex> saliency_background{
    "meshsal.saliency_background", "float", "saliency", "",
    "S_b of the patch: min-max normalised absorbed time with background seeds absorbing, [0,1]"};
inline constexpr Property<float, Entity::Vertex> saliency_foreground{
    "meshsal.saliency_foreground", "float", "saliency", "smooth",
    "S_f of the patch: 1 - min-max normalised absorbed time with foreground seeds absorbing, [0,1]"};
inline constexpr Property<int, Entity::Vertex> seed{
    "meshsal.seed", "int32", "saliency", "",
    "bit flags of the vertex's patch: 1 = background seed, 2 = foreground seed"};
inline constexpr Property<float, Entity::Vertex> saliency{
    "meshsal.saliency", "float", "smooth", "",
    "the final per-vertex saliency map, [0,1] (the fused map unless --preset paper, fusion.h)"};
inline constexpr Property<float, Entity::Vertex> saliency_chain{
    "meshsal.saliency_chain", "float", "smooth", "",
    "the chain's smoothed map (the paper's final map), kept by the fusion that replaced "
    "meshsal.saliency with the fused map, [0,1]"};

// ---- mesh properties ---------------------------------------------------------------------------
inline constexpr Property<int, Entity::Mesh> format_version{
    "meshsal.format_version", "int32", "every stage", "every stage",
    "version of this contract the file follows"};
inline constexpr Property<int, Entity::Mesh> source_vertex_count{
    "meshsal.source_vertex_count", "int32", "read", "(outputs in input order)",
    "number of vertices in the input file (outputs in input order have this many rows)"};
inline constexpr Property<std::string, Entity::Mesh> run_describe{
    "meshsal.run.describe", "string", "describe", "", "JSON record of the describe run"};
inline constexpr Property<std::string, Entity::Mesh> run_segment{
    "meshsal.run.segment", "string", "segment", "", "JSON record of the segment run"};
inline constexpr Property<std::string, Entity::Mesh> run_saliency{
    "meshsal.run.saliency", "string", "saliency", "", "JSON record of the saliency run"};
inline constexpr Property<std::string, Entity::Mesh> run_smooth{
    "meshsal.run.smooth", "string", "smooth", "", "JSON record of the smooth run"};
inline constexpr Property<std::string, Entity::Mesh> run_fusion{
    "meshsal.run.fusion", "string", "smooth", "",
    "JSON record of the fusion that wrote meshsal.saliency (weights, coarse radius); absent for "
    "the paper's map (--preset paper) and the baselines"};
inline constexpr Property<std::string, Entity::Mesh> run_prior{
    "meshsal.run.prior", "string", "prior", "",
    "JSON record of the height prior mixed into meshsal.saliency (--height-prior); absent when the "
    "map has no prior"};
inline constexpr Property<std::string, Entity::Mesh> run_simplify{
    "meshsal.run.simplify", "string", "simplify", "",
    "JSON record of the saliency-guided simplification that made this mesh (meshsal-simplify)"};

/// Untyped description of a contract property, for documentation and `meshsal-inspect`.
struct PropertyInfo {
  std::string name, entity, type_name, written_by, needed_by, meaning;
};
/// Every property above, in the order of docs/om-contract.md.
std::vector<PropertyInfo> contract();

const char* entity_name(Entity e);

// ---- typed access ------------------------------------------------------------------------------
template <class T, Entity E>
struct HandleOf;
template <class T>
struct HandleOf<T, Entity::Vertex> {
  using type = OpenMesh::VPropHandleT<T>;
};
template <class T>
struct HandleOf<T, Entity::Face> {
  using type = OpenMesh::FPropHandleT<T>;
};
template <class T>
struct HandleOf<T, Entity::Mesh> {
  using type = OpenMesh::MPropHandleT<T>;
};
template <class P>
using handle_t = typename HandleOf<typename P::value_type, P::entity>::type;

/// The OpenMesh property object behind a handle (vertex, face or mesh level).
template <class T>
OpenMesh::PropertyT<T>& property_object(Mesh& m, OpenMesh::VPropHandleT<T> h) { return m.property(h); }
template <class T>
OpenMesh::PropertyT<T>& property_object(Mesh& m, OpenMesh::FPropHandleT<T> h) { return m.property(h); }
template <class T>
OpenMesh::PropertyT<T>& property_object(Mesh& m, OpenMesh::MPropHandleT<T> h) { return m.mproperty(h); }

/// The name's OpenMesh type string if a property of that name exists on the entity, else nullopt.
std::optional<std::string> stored_type(const Mesh& mesh, Entity entity, const std::string& name);

/// The handle if the property exists with exactly the contract's type.
template <class P>
std::optional<handle_t<P>> find(const Mesh& mesh, const P& p) {
  handle_t<P> h;
  if (mesh.get_property_handle(h, p.name)) return h;
  return std::nullopt;
}

/// [[noreturn]] helper of `require`: throws MissingPropertyError naming the stage to run first.
[[noreturn]] void throw_missing(const Mesh& mesh, Entity entity, const char* name,
                                const char* type_name, const char* written_by,
                                const std::string& needed_by_stage);

/// The handle, or MissingPropertyError ("... run meshsal-<writer> first").
template <class P>
handle_t<P> require(const Mesh& mesh, const P& p, const std::string& needed_by_stage) {
  if (auto h = find(mesh, p)) return *h;
  throw_missing(mesh, P::entity, p.name, p.type_name, p.written_by, needed_by_stage);
}

/// The handle of the property, added (persistent) if absent. A same-named property of another type
/// is an InputError (it cannot be what the contract means).
template <class P>
handle_t<P> get_or_add(Mesh& mesh, const P& p) {
  if (auto h = find(mesh, p)) {
    property_object(mesh, *h).set_persistent(true);
    return *h;
  }
  if (auto t = stored_type(mesh, P::entity, p.name))
    throw InputError(std::string("property '") + p.name + "' has type " + *t + ", expected " +
                     p.type_name);
  handle_t<P> h;
  mesh.add_property(h, p.name);
  property_object(mesh, h).set_persistent(true);
  return h;
}

/// Removes the property if present (any type).
template <class P>
void remove(Mesh& mesh, const P& p) {
  if (auto h = find(mesh, p)) mesh.remove_property(*h);
}

}  // namespace props

/// Number of vertices of the input file (`meshsal.source_vertex_count`, else all vertices).
std::size_t source_vertex_count(const Mesh& mesh);

/// One run's record: options and results as a flat JSON object, stored in `meshsal.run.<stage>`.
class RunRecord {
public:
  explicit RunRecord(std::string stage);
  RunRecord& option(const std::string& key, double value);
  RunRecord& option(const std::string& key, long long value);
  RunRecord& option(const std::string& key, int value) { return option(key, (long long)value); }
  RunRecord& option(const std::string& key, bool value);
  RunRecord& option(const std::string& key, const std::string& value);
  RunRecord& option(const std::string& key, const char* value) { return option(key, std::string(value)); }
  RunRecord& result(const std::string& key, double value);
  RunRecord& result(const std::string& key, long long value);
  RunRecord& result(const std::string& key, int value) { return result(key, (long long)value); }
  RunRecord& result(const std::string& key, const std::string& value);
  const std::string& stage() const { return stage_; }
  std::string json() const;

private:
  std::string stage_;
  std::vector<std::pair<std::string, std::string>> options_, results_;  // values JSON-encoded
};

/// Stores the record as `meshsal.run.<stage>` and sets `meshsal.format_version`.
void store_run_record(Mesh& mesh, const RunRecord& record);
/// The stored JSON record of a stage, or "" when the stage has not run on this mesh.
std::string run_record(const Mesh& mesh, const std::string& stage);
/// Removes `meshsal.run.<stage>` if present (a stage whose result another stage has replaced).
void remove_run_record(Mesh& mesh, const std::string& stage);

}  // namespace meshsal
