// meshsal-eval: agreement of saliency maps with a per-vertex ground truth (meshsal/metrics.h).
//   meshsal-eval MAP GT [--mesh MESH] [--property NAME]
//       MAP: .om (`meshsal.saliency` or --property, in the input file's vertex order), .ply
//       (per-vertex `quality`) or .txt (one value per line). GT: .txt, `nan` = no value.
//       The area-weighted LCC uses the triangles of MAP (.om/.ply) or of --mesh.
//   meshsal-eval --dataset DIR [--method meshsal|lee2005|curvature] [--height-prior W] [--csv F] [--json F]
//       every DIR/meshes/<name>.obj against DIR/per_vertex/<name>_fixation_time.txt: the map of
//       the chosen method (with the stages' flags, and the height prior when W > 0), one row per
//       mesh and the means.
// Scores go to stdout as a text table; CSV/JSON files hold no timings (same bytes every run).
#include "cli.h"

#include "options_baselines.h"
#include "options_describe.h"
#include "options_prior.h"
#include "options_saliency.h"
#include "options_segment.h"
#include "options_smooth.h"

#include <meshsal/baselines.h>
#include <meshsal/describe.h>
#include <meshsal/error.h>
#include <meshsal/export.h>
#include <meshsal/io.h>
#include <meshsal/log.h>
#include <meshsal/metrics.h>
#include <meshsal/prior.h>
#include <meshsal/properties.h>
#include <meshsal/saliency.h>
#include <meshsal/segment.h>
#include <meshsal/smooth.h>
#include <meshsal/version.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace meshsal;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// ---- maps from files ---------------------------------------------------------------------------

/// The per-vertex `quality` of a PLY's vertex element (which must come first; ascii or binary).
std::vector<double> read_ply_quality(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IOError("cannot open " + path);
  std::string line, format;
  std::size_t count = 0;
  bool in_vertex = false, seen_element = false;
  struct Prop {
    std::string type, name;
  };
  std::vector<Prop> vprops;
  std::getline(in, line);
  if (line.rfind("ply", 0) != 0) throw InputError(path + ": not a PLY file");
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    if (key == "format") ls >> format;
    else if (key == "element") {
      std::string name;
      ls >> name;
      if (!seen_element && name != "vertex") throw InputError(path + ": the first PLY element is not 'vertex'");
      in_vertex = name == "vertex";
      if (in_vertex) ls >> count;
      seen_element = true;
    } else if (key == "property" && in_vertex) {
      Prop p;
      ls >> p.type;
      if (p.type == "list") throw InputError(path + ": list property in the vertex element");
      ls >> p.name;
      vprops.push_back(p);
    } else if (key == "end_header") break;
  }
  auto size_of = [&](const std::string& t) -> int {
    if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
    if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
    if (t == "int" || t == "uint" || t == "int32" || t == "uint32" || t == "float" || t == "float32") return 4;
    if (t == "double" || t == "float64") return 8;
    throw InputError(path + ": unknown PLY type '" + t + "'");
  };
  int qi = -1;
  for (std::size_t k = 0; k < vprops.size(); ++k)
    if (vprops[k].name == "quality") qi = static_cast<int>(k);
  if (qi < 0) throw InputError(path + ": the PLY has no per-vertex 'quality'");
  std::vector<double> out(count);
  if (format == "ascii") {
    for (std::size_t v = 0; v < count; ++v) {
      if (!std::getline(in, line)) throw InputError(path + ": truncated vertex list");
      std::istringstream ls(line);
      double x = 0;
      for (int k = 0; k <= qi; ++k)
        if (!(ls >> x)) throw InputError(path + ": bad vertex line " + std::to_string(v));
      out[v] = x;
    }
    return out;
  }
  const bool big = format == "binary_big_endian";
  if (!big && format != "binary_little_endian") throw InputError(path + ": unknown PLY format '" + format + "'");
  int stride = 0, offset = 0;
  for (int k = 0; k < static_cast<int>(vprops.size()); ++k) {
    if (k == qi) offset = stride;
    stride += size_of(vprops[static_cast<std::size_t>(k)].type);
  }
  const std::string qt = vprops[static_cast<std::size_t>(qi)].type;
  std::vector<unsigned char> rec(static_cast<std::size_t>(stride));
  for (std::size_t v = 0; v < count; ++v) {
    if (!in.read(reinterpret_cast<char*>(rec.data()), stride)) throw InputError(path + ": truncated vertex data");
    unsigned char b[8];
    const int sz = size_of(qt);
    for (int k = 0; k < sz; ++k) b[k] = rec[static_cast<std::size_t>(offset + (big ? sz - 1 - k : k))];
    double x = 0;
    if (qt == "float" || qt == "float32") { float f; std::memcpy(&f, b, 4); x = f; }
    else if (qt == "double" || qt == "float64") std::memcpy(&x, b, 8);
    else if (qt == "int" || qt == "int32") { std::int32_t i; std::memcpy(&i, b, 4); x = i; }
    else if (qt == "uint" || qt == "uint32") { std::uint32_t i; std::memcpy(&i, b, 4); x = i; }
    else if (qt == "short" || qt == "int16") { std::int16_t i; std::memcpy(&i, b, 2); x = i; }
    else if (qt == "ushort" || qt == "uint16") { std::uint16_t i; std::memcpy(&i, b, 2); x = i; }
    else if (qt == "char" || qt == "int8") x = static_cast<std::int8_t>(b[0]);
    else x = b[0];
    out[v] = x;
  }
  return out;
}

struct LoadedMap {
  std::vector<double> values;
  std::vector<double> areas;  ///< empty when no triangles are known
};

LoadedMap load_map(const std::string& path, const std::string& property, const std::string& mesh_path) {
  LoadedMap m;
  const std::string f = format_of(path);
  if (f == "om") {
    Mesh mesh;
    read_mesh(path, mesh);
    m.values = source_values(mesh, property);
    m.areas = vertex_areas(mesh);
  } else if (f == "ply") {
    m.values = read_ply_quality(path);
    if (mesh_path.empty()) {
      Mesh mesh;
      read_mesh(path, mesh);
      m.areas = vertex_areas(mesh);
    }
  } else if (f == "txt") {
    m.values = read_values_txt(path);
  } else {
    throw OptionError("MAP must be a .om, .ply or .txt file");
  }
  if (!mesh_path.empty()) {
    Mesh mesh;
    read_mesh(mesh_path, mesh);
    m.areas = vertex_areas(mesh);
    if (m.areas.size() != m.values.size())
      throw InputError("--mesh has " + std::to_string(m.areas.size()) + " vertices but the map " +
                       std::to_string(m.values.size()) + " values");
  }
  return m;
}

// ---- output ------------------------------------------------------------------------------------

std::string num(double v, int prec = 4) {
  if (std::isnan(v)) return "undefined";
  char b[32];
  std::snprintf(b, sizeof b, "%.*f", prec, v);
  return b;
}
std::string csv_num(double v) {
  if (std::isnan(v)) return "nan";
  char b[32];
  std::snprintf(b, sizeof b, "%.6f", v);
  return b;
}
std::string json_num(double v) {
  if (std::isnan(v)) return "null";
  char b[32];
  std::snprintf(b, sizeof b, "%.6f", v);
  return b;
}

struct Row {
  std::string name;
  std::size_t vertices = 0;
  std::vector<double> values;  // one per column
  bool failed = false;         // the map could not be computed
};

/// Text table (Markdown pipes), per-mesh rows then the mean of each column over defined values.
void print_table(std::ostream& out, const std::string& title, const std::vector<std::string>& cols,
                 const std::vector<Row>& rows) {
  if (!title.empty()) out << title << "\n\n";
  out << "| mesh | vertices |";
  for (auto& c : cols) out << " " << c << " |";
  out << "\n|---|---|";
  for (std::size_t i = 0; i < cols.size(); ++i) out << "---|";
  out << "\n";
  for (auto& r : rows) {
    out << "| " << r.name << " | " << r.vertices << " |";
    for (double v : r.values) out << " " << (r.failed ? std::string("failed") : num(v)) << " |";
    out << "\n";
  }
  if (rows.size() > 1) {
    out << "| **mean** (* = over the defined values only) | |";
    for (std::size_t c = 0; c < cols.size(); ++c) {
      double s = 0;
      std::size_t k = 0;
      for (auto& r : rows)
        if (!std::isnan(r.values[c])) s += r.values[c], ++k;
      out << " **" << num(k ? s / double(k) : kNaN) << "**" << (k < rows.size() ? "*" : "") << " |";
    }
    out << "\n";
  }
  out << "\n";
}

double mean_defined(const std::vector<Row>& rows, std::size_t c) {
  double s = 0;
  std::size_t k = 0;
  for (auto& r : rows)
    if (!std::isnan(r.values[c])) s += r.values[c], ++k;
  return k ? s / double(k) : kNaN;
}

const std::vector<std::string> kScoreCols{"LCC", "LCC area", "AUC", "NSS", "KLD"};

std::vector<double> score_values(const MetricScores& s) { return {s.lcc, s.lcc_weighted, s.auc, s.nss, s.kld}; }

// ---- dataset mode ------------------------------------------------------------------------------

struct Settings {
  cli::Method method = cli::Method::Meshsal;
  DescribeOptions describe;
  SegmentOptions segment;
  SaliencyOptions saliency;
  SmoothOptions smooth;
  Lee2005Options lee;
  cli::PriorFlags prior;
  MetricOptions metrics;
  std::string cache;
  std::string cache_key;  // the describe and segment flags given, and the version (see below)
  std::vector<std::string> only;
  bool diagnose = false;
};

/// The cache file's key: FNV-1a of the meshsal version, the describe and segment flags given on
/// the command line (the rest are the version's defaults) and the input file's size, in hex. A
/// run with other describe or segment flags, another version or another input gets another file.
std::string cache_key(const std::string& flags, const std::string& obj) {
  std::uint64_t h = 1469598103934665603ull;
  auto mix = [&h](const std::string& t) {
    for (unsigned char c : t) h = (h ^ c) * 1099511628211ull;
    h = (h ^ 0xffu) * 1099511628211ull;  // field separator
  };
  mix(version());
  mix(flags);
  std::error_code ec;
  mix(std::to_string(fs::file_size(obj, ec)));
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

/// describe + segment, or the cached result of an earlier run with the same key.
void describe_and_segment(Mesh& mesh, const std::string& obj, const std::string& name, const Settings& s) {
  std::string cached;
  if (!s.cache.empty()) {
    cached = (fs::path(s.cache) / (name + "." + cache_key(s.cache_key, obj) + ".segment.om")).string();
    if (fs::exists(cached)) {
      read_mesh(cached, mesh);
      return;
    }
  }
  read_mesh(obj, mesh);
  describe(mesh, s.describe);
  segment(mesh, s.segment);
  if (!cached.empty()) {
    keep_all_properties(mesh);
    write_mesh(mesh, cached);
  }
}

/// Diagnostic maps of the meshsal pipeline (per input vertex), for `--diagnose`.
std::vector<std::pair<std::string, std::vector<double>>> diagnostic_maps(const Mesh& mesh,
                                                                         const std::vector<double>& gt,
                                                                         UpAxis up) {
  std::vector<std::pair<std::string, std::vector<double>>> maps;
  const std::size_t n = source_vertex_count(mesh);
  // Descriptor distinctiveness: ‖z_v − mean z‖ per vertex and of its patch's mean descriptor.
  const auto hz = props::require(mesh, props::zernike, "eval");
  const auto hp = props::require(mesh, props::patch, "eval");
  std::size_t dim = 0;
  for (std::size_t i = 0; i < n && !dim; ++i) dim = mesh.property(hz, Mesh::VertexHandle(int(i))).size();
  std::vector<double> mean(dim, 0.0);
  std::size_t cnt = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const auto& z = mesh.property(hz, Mesh::VertexHandle(int(i)));
    if (z.size() != dim) continue;
    for (std::size_t k = 0; k < dim; ++k) mean[k] += z[k];
    ++cnt;
  }
  for (double& m : mean) m /= double(std::max<std::size_t>(cnt, 1));
  std::vector<double> dv(n, 0.0);
  int np = 0;
  for (std::size_t i = 0; i < n; ++i) np = std::max(np, mesh.property(hp, Mesh::VertexHandle(int(i))) + 1);
  std::vector<double> pz(std::size_t(np) * dim, 0.0), pcount(std::size_t(np), 0.0), pgt(std::size_t(np), 0.0),
      pgtn(std::size_t(np), 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const auto& z = mesh.property(hz, Mesh::VertexHandle(int(i)));
    const int p = mesh.property(hp, Mesh::VertexHandle(int(i)));
    if (z.size() != dim) continue;
    double d = 0;
    for (std::size_t k = 0; k < dim; ++k) d += (z[k] - mean[k]) * (z[k] - mean[k]);
    dv[i] = std::sqrt(d);
    if (p < 0) continue;
    for (std::size_t k = 0; k < dim; ++k) pz[std::size_t(p) * dim + k] += z[k];
    pcount[std::size_t(p)] += 1;
    if (!std::isnan(gt[i])) pgt[std::size_t(p)] += gt[i], pgtn[std::size_t(p)] += 1;
  }
  std::vector<double> pd(std::size_t(np), 0.0);
  for (int p = 0; p < np; ++p) {
    double d = 0;
    for (std::size_t k = 0; k < dim; ++k) {
      const double z = pcount[std::size_t(p)] > 0 ? pz[std::size_t(p) * dim + k] / pcount[std::size_t(p)] : 0.0;
      d += (z - mean[k]) * (z - mean[k]);
    }
    pd[std::size_t(p)] = std::sqrt(d);
  }
  std::vector<double> dp(n, 0.0), oracle(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const int p = mesh.property(hp, Mesh::VertexHandle(int(i)));
    if (p < 0) continue;
    dp[i] = pd[std::size_t(p)];
    oracle[i] = pgtn[std::size_t(p)] > 0 ? pgt[std::size_t(p)] / pgtn[std::size_t(p)] : 0.0;
  }
  maps.emplace_back("zernike distinctiveness (vertex)", dv);
  maps.emplace_back("zernike distinctiveness (patch)", dp);
  maps.emplace_back("S_b (background pass)", source_values(mesh, props::saliency_background.name));
  maps.emplace_back("S_f (before smoothing)", source_values(mesh, props::saliency_foreground.name));
  maps.emplace_back("final (smoothed)", source_values(mesh, props::saliency.name));
  maps.emplace_back("oracle: patch mean of GT", oracle);
  // The viewing prior alone (prior.h): vertices 0..n-1 are the input file's, in order.
  std::vector<double> height = height_map(mesh, up);
  height.resize(n);
  maps.emplace_back(std::string("height along ") + up_axis_name(up), height);
  return maps;
}

void run_dataset(const std::string& dir, const Settings& s, const std::string& csv, const std::string& json) {
  const fs::path meshes = fs::path(dir) / "meshes", pv = fs::path(dir) / "per_vertex";
  if (!fs::is_directory(meshes) || !fs::is_directory(pv))
    throw IOError("--dataset " + dir + " has no meshes/ and per_vertex/ folders");
  std::vector<std::string> names;
  for (auto& e : fs::directory_iterator(meshes))
    if (e.path().extension() == ".obj") names.push_back(e.path().stem().string());
  std::sort(names.begin(), names.end());
  if (!s.only.empty()) {
    for (auto& o : s.only)
      if (std::find(names.begin(), names.end(), o) == names.end())
        throw InputError("--only " + o + ": no meshes/" + o + ".obj in " + dir);
    names = s.only;
  }
  if (names.empty()) throw InputError("--dataset " + dir + ": no meshes/*.obj");
  if (!s.cache.empty()) fs::create_directories(s.cache);

  std::vector<Row> rows;
  std::vector<std::string> diag_cols;
  std::vector<Row> diag_lcc, diag_auc, seeds;
  for (std::size_t t = 0; t < names.size(); ++t) {
    const std::string& name = names[t];
    const std::string obj = (meshes / (name + ".obj")).string();
    const std::string gtp = (pv / (name + "_fixation_time.txt")).string();
    Timer timer;
    const std::vector<double> gt = read_values_txt(gtp);
    Mesh mesh;
    try {
      if (s.method == cli::Method::Meshsal) {
        describe_and_segment(mesh, obj, name, s);
        saliency(mesh, s.saliency);
        smooth(mesh, s.smooth);
      } else {
        read_mesh(obj, mesh);
        if (s.method == cli::Method::Lee2005) lee2005(mesh, s.lee);
        else curvature_saliency(mesh);
      }
      if (s.prior.enabled()) height_prior(mesh, s.prior.options());
    } catch (const SolverError& e) {
      // A numerical failure of one mesh's map is a result (reported as "failed"), not the end of
      // the study; bad files still stop the run.
      log_warning(name + ": the map could not be computed (" + e.what() + "); its row is 'failed'");
      rows.push_back({name, gt.size(), std::vector<double>(kScoreCols.size(), kNaN), true});
      continue;
    }
    const std::vector<double> map = source_values(mesh, props::saliency.name);
    const std::vector<double> areas = vertex_areas(mesh);
    MetricScores sc;
    try {
      sc = score(map, gt, &areas, s.metrics);
    } catch (const InputError& e) {
      throw InputError(name + ": " + e.what());
    }
    rows.push_back({name, map.size(), score_values(sc), false});
    std::ostringstream msg;
    msg << "[" << t + 1 << "/" << names.size() << "] " << name << " (" << map.size() << " vertices, "
        << cli::method_name(s.method) << "): LCC " << num(sc.lcc) << ", AUC " << num(sc.auc) << ", "
        << num(timer.seconds(), 1) << " s";
    log_info(msg.str());
    if (s.diagnose && s.method == cli::Method::Meshsal) {
      const auto maps = diagnostic_maps(mesh, gt, s.prior.up);
      diag_cols.clear();
      Row rl{name, map.size(), {}, false}, ra{name, map.size(), {}, false};
      for (auto& [label, m] : maps) {
        diag_cols.push_back(label);
        const MetricScores d = score(m, gt, nullptr, s.metrics);
        rl.values.push_back(d.lcc), ra.values.push_back(d.auc);
      }
      diag_lcc.push_back(rl), diag_auc.push_back(ra);
      // Seeds: mean GT over the background / foreground seed vertices relative to the mean GT,
      // and the fraction of them among the AUC positives (20 % by chance).
      const std::vector<double> flags = source_values(mesh, props::seed.name);
      std::vector<double> finite_gt;
      for (double g : gt)
        if (!std::isnan(g)) finite_gt.push_back(g);
      std::vector<double> sorted = finite_gt;
      const std::size_t k = std::size_t(std::ceil(s.metrics.positive_fraction * double(sorted.size())));
      std::nth_element(sorted.begin(), sorted.begin() + std::ptrdiff_t(k - 1), sorted.end(), std::greater<double>());
      const double thr = sorted[k - 1];
      double all = 0;
      for (double g : finite_gt) all += g;
      all /= double(finite_gt.size());
      Row rs{name, map.size(), {}, false};
      for (int bit : {1, 2}) {
        double sum = 0, pos = 0, c = 0;
        for (std::size_t i = 0; i < gt.size(); ++i)
          if (!std::isnan(gt[i]) && (int(flags[i]) & bit)) sum += gt[i], pos += gt[i] >= thr, c += 1;
        rs.values.push_back(c ? (sum / c) / all : kNaN);
        rs.values.push_back(c ? pos / c : kNaN);
        rs.values.push_back(c / double(finite_gt.size()));
      }
      seeds.push_back(rs);
    }
  }
  std::ostringstream title;
  title << "method " << cli::method_name(s.method);
  if (s.method == cli::Method::Meshsal) title << ", sigma2 = " << s.saliency.sigma2;
  if (s.prior.enabled()) title << ", height prior " << s.prior.weight << " along " << up_axis_name(s.prior.up);
  print_table(std::cout, title.str(), kScoreCols, rows);
  if (!diag_lcc.empty()) {
    print_table(std::cout, "diagnostic maps: LCC", diag_cols, diag_lcc);
    print_table(std::cout, "diagnostic maps: AUC", diag_cols, diag_auc);
    print_table(std::cout,
                "seeds: mean GT over the seed vertices / mean GT, fraction of them in the top 20 %, "
                "share of the vertices",
                {"bg GT ratio", "bg in top 20%", "bg share", "fg GT ratio", "fg in top 20%", "fg share"},
                seeds);
  }
  if (!csv.empty()) {
    write_atomically(csv, [&](std::ostream& out) {
      out << "mesh,vertices,lcc,lcc_area,auc,nss,kld\n";
      for (auto& r : rows) {
        out << r.name << "," << r.vertices;
        for (double v : r.values) out << "," << (r.failed ? std::string("failed") : csv_num(v));
        out << "\n";
      }
      out << "mean,";
      for (std::size_t c = 0; c < kScoreCols.size(); ++c) out << "," << csv_num(mean_defined(rows, c));
      out << "\n";
    });
  }
  if (!json.empty()) {
    write_atomically(json, [&](std::ostream& out) {
      const char* keys[] = {"lcc", "lcc_area", "auc", "nss", "kld"};
      out << "{\n  \"method\": \"" << cli::method_name(s.method) << "\",\n";
      if (s.method == cli::Method::Meshsal) out << "  \"sigma2\": " << json_num(s.saliency.sigma2) << ",\n";
      if (s.prior.enabled())
        out << "  \"height_prior\": " << json_num(s.prior.weight) << ",\n  \"up_axis\": \"" << up_axis_name(s.prior.up)
            << "\",\n";
      out << "  \"meshes\": [\n";
      for (std::size_t i = 0; i < rows.size(); ++i) {
        out << "    {\"mesh\": \"" << rows[i].name << "\", \"vertices\": " << rows[i].vertices;
        for (std::size_t c = 0; c < kScoreCols.size(); ++c) out << ", \"" << keys[c] << "\": " << json_num(rows[i].values[c]);
        out << (rows[i].failed ? ", \"failed\": true" : "") << "}" << (i + 1 < rows.size() ? "," : "") << "\n";
      }
      out << "  ],\n  \"mean\": {";
      for (std::size_t c = 0; c < kScoreCols.size(); ++c)
        out << (c ? ", " : "") << "\"" << keys[c] << "\": " << json_num(mean_defined(rows, c));
      out << "}\n}\n";
    });
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Scores per-vertex saliency maps against a per-vertex ground truth: LCC (Pearson, and\n"
               "area-weighted), AUC (top 20 % of the ground truth as positives), NSS and KLD\n"
               "(meshsal/metrics.h). Single map: meshsal-eval MAP GT. Dataset: meshsal-eval --dataset DIR.",
               "meshsal-eval"};
  std::string map_path, gt_path, mesh_path, property = props::saliency.name, dataset, csv, json;
  cli::CommonOptions common;
  Settings s;
  app.add_option("MAP", map_path, "Map: .om (--property), .ply (vertex quality) or .txt (one value a line)");
  app.add_option("GT", gt_path, "Ground truth .txt, one value per input vertex, nan = no value");
  app.add_option("--mesh", mesh_path, "Mesh of the map (for the area-weighted LCC of a .txt map)");
  app.add_option("--property", property, "Float vertex property of a .om map")->capture_default_str();
  app.add_option("--dataset", dataset, "Folder with meshes/<name>.obj and per_vertex/<name>_fixation_time.txt");
  cli::add_method_option(app, s.method);
  app.add_option("--csv", csv, "Dataset mode: also write the table as CSV");
  app.add_option("--json", json, "Dataset mode: also write the table as JSON");
  app.add_option("--cache", s.cache,
                 "Dataset mode, meshsal: keep/reuse each mesh's describe+segment result in this folder "
                 "(<name>.<key>.segment.om, the key a hash of the version, the describe and segment "
                 "flags and the input's size)");
  app.add_option("--only", s.only, "Dataset mode: just these meshes (names without .obj, in this order)")
      ->delimiter(',');
  app.add_flag("--diagnose", s.diagnose,
               "Dataset mode, meshsal: also score the intermediate maps (descriptor distinctiveness, "
               "S_b, S_f before smoothing, a patch oracle) and the seeds");
  app.add_option("--positive-fraction", s.metrics.positive_fraction,
                 "AUC/NSS positives: this top fraction of the ground truth")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  cli::add_describe_options(app, s.describe);
  cli::add_segment_options(app, s.segment);
  cli::add_saliency_options(app, s.saliency);
  cli::add_smooth_options(app, s.smooth);
  cli::add_lee2005_options(app, s.lee);
  cli::add_prior_options(app, s.prior);
  cli::add_up_option(&app, s.prior.up);
  cli::add_common_options(app, common);
  return cli::run(app, argc, argv, [&] {
    cli::apply_common_options(common);
    s.saliency.up = s.prior.up;  // the one --up
    for (const char* group : {"describe", "segment"})
      for (const CLI::Option* opt : app.get_option_group(group)->get_options()) {
        if (!opt->count()) continue;
        s.cache_key += opt->get_name() + "=";
        for (const std::string& v : opt->results()) s.cache_key += v + ",";
        s.cache_key += ";";
      }
    if (!dataset.empty()) {
      if (!map_path.empty() || !gt_path.empty()) throw OptionError("--dataset takes no MAP or GT");
      // Dataset mode shows its per-mesh progress unless --quiet.
      if (!common.quiet && log_level() < LogLevel::Info) set_log_level(LogLevel::Info);
      run_dataset(dataset, s, csv, json);
      return;
    }
    if (map_path.empty() || gt_path.empty()) throw OptionError("MAP and GT are required (or --dataset DIR)");
    if (!csv.empty() || !json.empty()) throw OptionError("--csv and --json belong to --dataset mode");
    if (s.prior.enabled()) throw OptionError("--height-prior belongs to --dataset mode (or to meshsal, which writes the map)");
    const LoadedMap m = load_map(map_path, property, mesh_path);
    const std::vector<double> gt = read_values_txt(gt_path);
    const MetricScores sc = score(m.values, gt, m.areas.empty() ? nullptr : &m.areas, s.metrics);
    std::printf("vertices %zu\nscored %zu\npositives %zu\nLCC %s\nLCC_area %s\nAUC %s\nNSS %s\nKLD %s\n",
                m.values.size(), sc.scored, sc.positives, num(sc.lcc, 6).c_str(),
                m.areas.empty() ? "n/a" : num(sc.lcc_weighted, 6).c_str(), num(sc.auc, 6).c_str(),
                num(sc.nss, 6).c_str(), num(sc.kld, 6).c_str());
  });
}
