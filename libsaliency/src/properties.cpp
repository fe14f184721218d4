#include <meshsal/properties.h>

#include <cmath>
#include <cstdio>
#include <sstream>

namespace meshsal {
namespace props {

const char* entity_name(Entity e) {
  switch (e) {
    case Entity::Vertex: return "vertex";
    case Entity::Face: return "face";
    case Entity::Mesh: return "mesh";
  }
  return "?";
}

namespace {
template <class P>
PropertyInfo info(const P& p) {
  return {p.name, entity_name(P::entity), p.type_name, p.written_by, p.needed_by, p.meaning};
}
}  // namespace

std::vector<PropertyInfo> contract() {
  return {info(source_vertex),       info(zernike),          info(segment),
          info(patch),               info(saliency_background), info(saliency_foreground),
          info(seed),                info(saliency),         info(saliency_chain),
          info(format_version),      info(source_vertex_count), info(run_describe),
          info(run_segment),         info(run_saliency),     info(run_smooth),
          info(run_fusion),          info(run_prior),       info(run_simplify)};
}

std::optional<std::string> stored_type(const Mesh& mesh, Entity entity, const std::string& name) {
  auto search = [&](auto begin, auto end) -> std::optional<std::string> {
    for (auto it = begin; it != end; ++it)
      if (*it && (*it)->name() == name) return (*it)->internal_type_name();
    return std::nullopt;
  };
  switch (entity) {
    case Entity::Vertex: return search(mesh.vprops_begin(), mesh.vprops_end());
    case Entity::Face: return search(mesh.fprops_begin(), mesh.fprops_end());
    case Entity::Mesh: return search(mesh.mprops_begin(), mesh.mprops_end());
  }
  return std::nullopt;
}

void throw_missing(const Mesh& mesh, Entity entity, const char* name, const char* type_name,
                   const char* written_by, const std::string& needed_by_stage) {
  std::string what = std::string(entity_name(entity)) + " property '" + name + "'";
  std::string first = std::string("meshsal-") + written_by;
  if (auto t = stored_type(mesh, entity, name))
    throw MissingPropertyError(needed_by_stage + ": input's " + what + " has type " + *t +
                                   ", expected " + type_name + " (run " + first +
                                   " first with this meshsal)",
                               name, written_by);
  throw MissingPropertyError(needed_by_stage + ": input lacks " + what + " (run " + first +
                                 " first)",
                             name, written_by);
}

}  // namespace props

std::size_t source_vertex_count(const Mesh& mesh) {
  if (auto h = props::find(mesh, props::source_vertex_count)) {
    int n = mesh.property(*h);
    if (n >= 0 && static_cast<std::size_t>(n) <= mesh.n_vertices()) return static_cast<std::size_t>(n);
  }
  return mesh.n_vertices();
}

namespace {
std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}
std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}
std::string json_object(const std::vector<std::pair<std::string, std::string>>& kv) {
  std::string out = "{";
  for (std::size_t i = 0; i < kv.size(); ++i) {
    if (i) out += ",";
    out += json_string(kv[i].first) + ":" + kv[i].second;
  }
  return out + "}";
}
}  // namespace

RunRecord::RunRecord(std::string stage) : stage_(std::move(stage)) {}
RunRecord& RunRecord::option(const std::string& k, double v) { options_.emplace_back(k, json_number(v)); return *this; }
RunRecord& RunRecord::option(const std::string& k, long long v) { options_.emplace_back(k, std::to_string(v)); return *this; }
RunRecord& RunRecord::option(const std::string& k, bool v) { options_.emplace_back(k, v ? "true" : "false"); return *this; }
RunRecord& RunRecord::option(const std::string& k, const std::string& v) { options_.emplace_back(k, json_string(v)); return *this; }
RunRecord& RunRecord::result(const std::string& k, double v) { results_.emplace_back(k, json_number(v)); return *this; }
RunRecord& RunRecord::result(const std::string& k, long long v) { results_.emplace_back(k, std::to_string(v)); return *this; }
RunRecord& RunRecord::result(const std::string& k, const std::string& v) { results_.emplace_back(k, json_string(v)); return *this; }

std::string RunRecord::json() const {
  return "{\"stage\":" + json_string(stage_) + ",\"version\":" + json_string(MESHSAL_VERSION) +
         ",\"format_version\":" + std::to_string(props::kFormatVersion) +
         ",\"options\":" + json_object(options_) + ",\"results\":" + json_object(results_) + "}";
}

void store_run_record(Mesh& mesh, const RunRecord& record) {
  auto v = props::get_or_add(mesh, props::format_version);
  mesh.property(v) = props::kFormatVersion;
  OpenMesh::MPropHandleT<std::string> h;
  const std::string name = "meshsal.run." + record.stage();
  if (!mesh.get_property_handle(h, name)) mesh.add_property(h, name);
  mesh.mproperty(h).set_persistent(true);
  mesh.property(h) = record.json();
}

std::string run_record(const Mesh& mesh, const std::string& stage) {
  OpenMesh::MPropHandleT<std::string> h;
  if (!mesh.get_property_handle(h, "meshsal.run." + stage)) return "";
  return mesh.property(h);
}

void remove_run_record(Mesh& mesh, const std::string& stage) {
  OpenMesh::MPropHandleT<std::string> h;
  if (mesh.get_property_handle(h, "meshsal.run." + stage)) mesh.remove_property(h);
}

}  // namespace meshsal
