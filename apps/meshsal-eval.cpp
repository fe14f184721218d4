// meshsal-eval: agreement of saliency maps with a per-vertex ground truth (meshsal/metrics.h) and
// the evaluation protocol (meshsal/evaluation.h).
//   meshsal-eval MAP GT [--mesh MESH] [--property NAME]
//       MAP: .om (`meshsal.saliency` or --property, in the input file's vertex order), .ply
//       (per-vertex `quality`) or .txt (one value per line). GT: .txt, `nan` = no value.
//       The area-weighted LCC uses the triangles of MAP (.om/.ply) or of --mesh.
//   meshsal-eval --dataset DIR [--method meshsal|lee2005|curvature] [--height-prior W] [--csv F] [--json F]
//       every DIR/meshes/<name>.obj against DIR/per_vertex/<name>_fixation_time.txt: the map of
//       the chosen method (with the stages' flags, and the height prior when W > 0), one row per
//       mesh and the means.
//   meshsal-eval --featurepoints FP --meshes MESHES [method and stage flags]
//       the map's percentile at the PSB feature points and their share in its top 20 %.
//   meshsal-eval --dataset DIR --folds K --candidates FILE [--featurepoints FP --meshes MESHES]
//       cross-validation by mesh over the option sets of FILE (one a line).
// Scores go to stdout as a text table; CSV/JSON files hold no timings (same bytes every run).
#include "cli.h"

#include "options_baselines.h"
#include "options_describe.h"
#include "options_fusion.h"
#include "options_prior.h"
#include "options_saliency.h"
#include "options_segment.h"
#include "options_smooth.h"

#include <meshsal/baselines.h>
#include <meshsal/describe.h>
#include <meshsal/error.h>
#include <meshsal/evaluation.h>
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

/// The mean of the values that are not NaN (NaN when none).
double mean_of(const std::vector<double>& v) {
  double s = 0;
  std::size_t k = 0;
  for (double x : v)
    if (!std::isnan(x)) s += x, ++k;
  return k ? s / double(k) : kNaN;
}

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
std::string value_text(double v) {  // a ridge as typed: 42, 1e+09
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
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

// ---- option sets -------------------------------------------------------------------------------

/// The method and stage flags, bound here; `method_settings` turns them into the library's.
struct Settings {
  cli::Method method = cli::Method::Meshsal;
  DescribeOptions describe;
  SegmentOptions segment;
  SaliencyOptions saliency;
  SmoothOptions smooth;
  Lee2005Options lee;
  cli::PriorFlags prior;
  cli::FusionFlags fusion;
};

/// The stage groups (describe, segment, saliency, smooth, lee2005, prior, --up): the command line
/// and every --candidates line are parsed with these same groups.
void add_stage_options(CLI::App& app, Settings& s) {
  cli::add_describe_options(app, s.describe);
  cli::add_segment_options(app, s.segment);
  cli::add_saliency_options(app, s.saliency);
  cli::add_smooth_options(app, s.smooth);
  cli::add_lee2005_options(app, s.lee);
  cli::add_prior_options(app, s.prior);
  cli::add_fusion_options(app, s.fusion);
  cli::add_up_option(&app, s.prior.up);
}

/// The describe and segment flags as typed ("--radius=0.005,;"), for the cache key's salt.
std::string typed_flags(const CLI::App& app) {
  std::string key;
  for (const char* group : {"describe", "segment"})
    for (const CLI::Option* opt : app.get_option_group(group)->get_options()) {
      if (!opt->count()) continue;
      key += opt->get_name() + "=";
      for (const std::string& v : opt->results()) key += v + ",";
      key += ";";
    }
  return key;
}

MethodSettings method_settings(const Settings& s, const std::string& salt) {
  MethodSettings m;
  m.method = s.method == cli::Method::Lee2005     ? SaliencyMethod::Lee2005
             : s.method == cli::Method::Curvature ? SaliencyMethod::Curvature
                                                  : SaliencyMethod::Meshsal;
  m.describe = s.describe;
  m.segment = s.segment;
  m.saliency = s.saliency;
  m.saliency.up = s.prior.up;  // the one --up
  m.smooth = s.smooth;
  m.lee = s.lee;
  m.prior = {s.prior.enabled() ? s.prior.weight : 0.0, s.prior.up};
  m.fusion = s.fusion.enabled();
  m.fusion_options = s.fusion.resolved();
  m.cache_salt = salt;
  return m;
}

struct Candidate {
  std::size_t line = 0;  ///< 1-based line of the --candidates file
  std::string text;      ///< the line, trimmed
  MethodSettings settings;
};

/// The --candidates file: one option set a line (method and stage flags, parsed with the same
/// groups as the command line, starting from the command line's values); empty lines and lines
/// starting with '#' are skipped. A bad line is an OptionError naming it.
std::vector<Candidate> read_candidates(const std::string& path, const Settings& base, const std::string& base_salt) {
  std::ifstream in(path);
  if (!in) throw IOError("cannot open --candidates " + path);
  std::vector<Candidate> out;
  std::string line;
  for (std::size_t no = 1; std::getline(in, line); ++no) {
    const std::size_t a = line.find_first_not_of(" \t\r"), b = line.find_last_not_of(" \t\r");
    if (a == std::string::npos || line[a] == '#') continue;
    const std::string text = line.substr(a, b - a + 1);
    Settings s = base;
    CLI::App p{"candidate", "candidate"};
    p.set_help_flag();
    cli::add_method_option(p, s.method);
    add_stage_options(p, s);
    try {
      p.parse(text, false);
    } catch (const CLI::ParseError& e) {
      throw OptionError("--candidates " + path + " line " + std::to_string(no) + ": " + cli::usage_message(e));
    }
    out.push_back({no, text, method_settings(s, base_salt + "|" + typed_flags(p))});
  }
  if (out.empty()) throw OptionError("--candidates " + path + ": no option set (every line is empty or a comment)");
  return out;
}

std::string method_title(const MethodSettings& s) {
  std::ostringstream title;
  title << "method " << saliency_method_name(s.method);
  if (s.method == SaliencyMethod::Meshsal)
    title << (s.fusion ? " (the fusion)" : " (preset paper: the chain's map)") << ", sigma2 = " << s.saliency.sigma2;
  if (s.prior.weight > 0.0) title << ", height prior " << s.prior.weight << " along " << up_axis_name(s.prior.up);
  return title.str();
}

std::string json_string(const std::string& t) {
  std::string o = "\"";
  for (char c : t) {
    if (c == '"' || c == '\\') o += '\\';
    o += c;
  }
  return o + "\"";
}

// ---- dataset mode ------------------------------------------------------------------------------

void run_dataset(const std::string& dir, const std::vector<std::string>& only, const MethodSettings& s,
                 const EvaluationOptions& eo, const std::string& csv, const std::string& json) {
  const std::vector<GazeItem> items = gaze_dataset(dir, only);
  const std::vector<MeshEvaluation> evals = evaluate_gaze(items, s, eo);
  std::vector<Row> rows;
  std::vector<std::string> diag_cols;
  std::vector<Row> diag_lcc, diag_auc, seeds;
  for (const MeshEvaluation& e : evals) {
    rows.push_back({e.name, e.vertices, score_values(e.scores), e.failed});
    if (!e.diagnosed) continue;
    diag_cols = e.diagnosis.labels;
    diag_lcc.push_back({e.name, e.vertices, e.diagnosis.lcc, false});
    diag_auc.push_back({e.name, e.vertices, e.diagnosis.auc, false});
    seeds.push_back({e.name, e.vertices, {e.diagnosis.seeds.begin(), e.diagnosis.seeds.end()}, false});
  }
  print_table(std::cout, method_title(s), kScoreCols, rows);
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
      out << "{\n  \"method\": \"" << saliency_method_name(s.method) << "\",\n";
      if (s.method == SaliencyMethod::Meshsal) out << "  \"sigma2\": " << json_num(s.saliency.sigma2) << ",\n";
      if (s.prior.weight > 0.0)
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

// ---- feature points ----------------------------------------------------------------------------

double fp_mean(const std::vector<FeaturePointEvaluation>& ev, bool top) {
  std::vector<double> v;
  for (auto& e : ev) v.push_back(top ? e.scores.top_share : e.scores.percentile);
  double s = 0;
  std::size_t k = 0;
  for (double x : v)
    if (!std::isnan(x)) s += x, ++k;
  return k ? s / double(k) : kNaN;
}

void run_featurepoints(const std::vector<FeaturePointItem>& items, const MethodSettings& s, const EvaluationOptions& eo,
                       const std::string& csv, const std::string& json) {
  const std::vector<FeaturePointEvaluation> ev = evaluate_feature_points(items, s, eo);
  std::cout << "feature points: " << method_title(s)
            << " (percentile: share of the mesh's vertices below the point's vertex, ties half, averaged over "
               "the points; top 20 %: share of the points whose vertex is in the map's top 20 %, ties at the "
               "threshold included)\n\n";
  std::cout << "| mesh | vertices | points | percentile | top 20 % | points off their vertex |\n"
               "|---|---|---|---|---|---|\n";
  for (auto& e : ev) {
    std::cout << "| " << e.name << " | " << e.vertices << " | " << e.scores.points << " | "
              << (e.failed ? "failed" : num(e.scores.percentile)) << " | "
              << (e.failed ? "failed" : num(e.scores.top_share)) << " | " << e.misplaced << " |\n";
  }
  std::cout << "| **mean** (over the meshes) | | | **" << num(fp_mean(ev, false)) << "** | **" << num(fp_mean(ev, true))
            << "** | |\n\n";
  if (!csv.empty())
    write_atomically(csv, [&](std::ostream& out) {
      out << "mesh,vertices,points,percentile,top_share,misplaced\n";
      for (auto& e : ev)
        out << e.name << "," << e.vertices << "," << e.scores.points << ","
            << (e.failed ? std::string("failed") : csv_num(e.scores.percentile)) << ","
            << (e.failed ? std::string("failed") : csv_num(e.scores.top_share)) << "," << e.misplaced << "\n";
      out << "mean,,," << csv_num(fp_mean(ev, false)) << "," << csv_num(fp_mean(ev, true)) << ",\n";
    });
  if (!json.empty())
    write_atomically(json, [&](std::ostream& out) {
      out << "{\n  \"method\": \"" << saliency_method_name(s.method) << "\",\n  \"feature_points\": [\n";
      for (std::size_t i = 0; i < ev.size(); ++i)
        out << "    {\"mesh\": \"" << ev[i].name << "\", \"vertices\": " << ev[i].vertices
            << ", \"points\": " << ev[i].scores.points << ", \"percentile\": " << json_num(ev[i].scores.percentile)
            << ", \"top_share\": " << json_num(ev[i].scores.top_share) << ", \"misplaced\": " << ev[i].misplaced
            << (ev[i].failed ? ", \"failed\": true" : "") << "}" << (i + 1 < ev.size() ? "," : "") << "\n";
      out << "  ],\n  \"mean\": {\"percentile\": " << json_num(fp_mean(ev, false))
          << ", \"top_share\": " << json_num(fp_mean(ev, true)) << "}\n}\n";
    });
}

// ---- cross-validation --------------------------------------------------------------------------

struct CvInput {
  std::vector<GazeItem> gaze;
  std::vector<FeaturePointItem> fp;
  std::vector<Candidate> candidates;
  std::vector<CandidateScores> scores;
};

std::string pair_text(double a, double b) { return num(a, 3) + " / " + num(b, 3); }

void run_cv(const CvInput& in, const CrossValidationOptions& co, const std::string& csv, const std::string& json) {
  const CrossValidationResult r = cross_validate(in.scores, co);
  const bool fp = !in.fp.empty();
  const std::size_t nc = in.candidates.size();
  auto names = [](const std::vector<std::size_t>& idx, auto get) {
    std::string t;
    for (std::size_t i : idx) t += (t.empty() ? "" : ", ") + get(i);
    return t;
  };
  auto gaze_name = [&](std::size_t i) { return in.gaze[i].name; };
  auto fp_name = [&](std::size_t i) { return in.fp[i].id; };
  auto& out = std::cout;
  out << "cross-validation by mesh: " << in.gaze.size() << " gaze meshes in " << r.folds
      << " folds (sorted by name, mesh i in fold i mod " << r.folds << ")";
  if (fp)
    out << ", " << in.fp.size() << " feature-point meshes in " << r.fp_folds << " folds (sorted by id, the same rule)";
  out << "; each fold's set is chosen on the other folds' meshes by mean LCC, then mean AUC";
  if (fp) out << ", among the sets whose mean feature-point percentile there is within " << co.fp_margin << " of the best";
  out << "\n\n";

  out << "candidates (in-sample: every mesh)\n\n| # | line | LCC | AUC |" << (fp ? " FP percentile | FP top 20 % |" : "")
      << "\n|---|---|---|---|" << (fp ? "---|---|" : "") << "\n";
  std::vector<std::size_t> all_g(in.gaze.size()), all_f(in.fp.size());
  for (std::size_t i = 0; i < all_g.size(); ++i) all_g[i] = i;
  for (std::size_t i = 0; i < all_f.size(); ++i) all_f[i] = i;
  for (std::size_t c = 0; c < nc; ++c) {
    const CandidateScores& sc = in.scores[c];
    out << "| " << c + 1 << " | `" << in.candidates[c].text << "` | " << num(mean_of(sc.lcc), 3) << " | "
        << num(mean_of(sc.auc), 3) << " |";
    if (fp) out << " " << num(mean_of(sc.fp_percentile), 3) << " | " << num(mean_of(sc.fp_top), 3) << " |";
    out << "\n";
  }
  out << "\nper fold: the chosen set, its training means and its held-out means\n\n"
         "| fold | held-out meshes | chosen | train LCC | train AUC | held-out LCC | held-out AUC |"
      << (fp ? " eligible | train FP percentile | held-out FP meshes | held-out FP percentile | held-out FP top 20 % |" : "")
      << "\n|---|---|---|---|---|---|---|" << (fp ? "---|---|---|---|---|" : "") << "\n";
  for (std::size_t f = 0; f < r.per_fold.size(); ++f) {
    const CrossValidationFold& cf = r.per_fold[f];
    const std::size_t c = cf.chosen;
    out << "| " << f + 1 << " | " << names(cf.test, gaze_name) << " | " << c + 1 << ": `" << in.candidates[c].text
        << "` | " << num(cf.train[c].lcc, 3) << " | " << num(cf.train[c].auc, 3) << " | " << num(cf.held_out[c].lcc, 3)
        << " | " << num(cf.held_out[c].auc, 3) << " |";
    if (fp) {
      std::string el;
      for (std::size_t k = 0; k < nc; ++k)
        if (cf.eligible[k]) el += (el.empty() ? "" : ",") + std::to_string(k + 1);
      out << " " << el << " | " << num(cf.train[c].fp_percentile, 3) << " | "
          << (cf.fp_test.empty() ? std::string("none") : names(cf.fp_test, fp_name)) << " | "
          << (cf.fp_test.empty() ? std::string("") : num(cf.held_out[c].fp_percentile, 3)) << " | "
          << (cf.fp_test.empty() ? std::string("") : num(cf.held_out[c].fp_top, 3)) << " |";
    }
    out << "\n";
  }
  out << "\ncross-validated: the chosen sets on held-out meshes\n\n| | LCC | AUC |"
      << (fp ? " FP percentile | FP top 20 % |" : "") << "\n|---|---|---|" << (fp ? "---|---|" : "") << "\n";
  for (int k = 0; k < 2; ++k) {
    const SetMeans& m = k ? r.fold_mean : r.pooled;
    out << "| " << (k ? "mean of the per-fold means" : "mean over the held-out meshes") << " | **" << num(m.lcc, 3)
        << "** | **" << num(m.auc, 3) << "** |";
    if (fp) out << " **" << num(m.fp_percentile, 3) << "** | **" << num(m.fp_top, 3) << "** |";
    out << "\n";
  }
  auto fold_header = [&out](std::size_t folds) {  // "| # | line | fold 1 | ... |" and its rule
    out << "| # | line |";
    for (std::size_t f = 0; f < folds; ++f) out << " fold " << f + 1 << " |";
    out << "\n|---|---|";
    for (std::size_t f = 0; f < folds; ++f) out << "---|";
    out << "\n";
  };
  out << "\nevery candidate on each held-out fold: LCC / AUC (* = the fold's chosen set)\n\n";
  fold_header(r.folds);
  for (std::size_t c = 0; c < nc; ++c) {
    out << "| " << c + 1 << " | `" << in.candidates[c].text << "` |";
    for (auto& cf : r.per_fold)
      out << " " << (cf.chosen == c ? "**" : "") << pair_text(cf.held_out[c].lcc, cf.held_out[c].auc)
          << (cf.chosen == c ? "** *" : "") << " |";
    out << "\n";
  }
  if (fp) {
    out << "\nevery candidate on each held-out feature-point fold: percentile / top 20 % (* = chosen)\n\n";
    fold_header(r.fp_folds);
    for (std::size_t c = 0; c < nc; ++c) {
      out << "| " << c + 1 << " | `" << in.candidates[c].text << "` |";
      for (std::size_t f = 0; f < r.fp_folds; ++f) {
        const CrossValidationFold& cf = r.per_fold[f];
        out << " " << (cf.chosen == c ? "**" : "") << pair_text(cf.held_out[c].fp_percentile, cf.held_out[c].fp_top)
            << (cf.chosen == c ? "** *" : "") << (cf.eligible[c] ? "" : " (not eligible)") << " |";
      }
      out << "\n";
    }
  }
  out << "\n";
  if (!csv.empty())
    write_atomically(csv, [&](std::ostream& o) {
      o << "fold,candidate,line,chosen,eligible,train_lcc,train_auc,train_fp_percentile,test_lcc,test_auc,"
           "test_fp_percentile,test_fp_top\n";
      auto line_csv = [](const std::string& t) {
        std::string q = "\"";
        for (char ch : t) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
        return q + "\"";
      };
      for (std::size_t f = 0; f < r.per_fold.size(); ++f) {
        const CrossValidationFold& cf = r.per_fold[f];
        for (std::size_t c = 0; c < nc; ++c)
          o << f + 1 << "," << c + 1 << "," << line_csv(in.candidates[c].text) << "," << (cf.chosen == c) << ","
            << int(cf.eligible[c]) << "," << csv_num(cf.train[c].lcc) << "," << csv_num(cf.train[c].auc) << ","
            << csv_num(cf.train[c].fp_percentile) << "," << csv_num(cf.held_out[c].lcc) << ","
            << csv_num(cf.held_out[c].auc) << "," << csv_num(cf.held_out[c].fp_percentile) << ","
            << csv_num(cf.held_out[c].fp_top) << "\n";
      }
      for (int k = 0; k < 2; ++k) {
        const SetMeans& m = k ? r.fold_mean : r.pooled;
        o << (k ? "cv_fold_mean" : "cv_pooled") << ",,,,,,,," << csv_num(m.lcc) << "," << csv_num(m.auc) << ","
          << csv_num(m.fp_percentile) << "," << csv_num(m.fp_top) << "\n";
      }
    });
  if (!json.empty())
    write_atomically(json, [&](std::ostream& o) {
      auto means = [](const SetMeans& m) {
        return "{\"lcc\": " + json_num(m.lcc) + ", \"auc\": " + json_num(m.auc) +
               ", \"fp_percentile\": " + json_num(m.fp_percentile) + ", \"fp_top\": " + json_num(m.fp_top) + "}";
      };
      o << "{\n  \"folds\": " << r.folds << ",\n  \"fp_folds\": " << r.fp_folds << ",\n  \"fp_margin\": "
        << json_num(co.fp_margin) << ",\n  \"candidates\": [\n";
      for (std::size_t c = 0; c < nc; ++c)
        o << "    {\"line\": " << json_string(in.candidates[c].text) << ", \"line_number\": " << in.candidates[c].line
          << "}" << (c + 1 < nc ? "," : "") << "\n";
      o << "  ],\n  \"per_fold\": [\n";
      for (std::size_t f = 0; f < r.per_fold.size(); ++f) {
        const CrossValidationFold& cf = r.per_fold[f];
        o << "    {\"fold\": " << f + 1 << ", \"test\": [";
        for (std::size_t k = 0; k < cf.test.size(); ++k) o << (k ? ", " : "") << json_string(in.gaze[cf.test[k]].name);
        o << "], \"fp_test\": [";
        for (std::size_t k = 0; k < cf.fp_test.size(); ++k) o << (k ? ", " : "") << json_string(in.fp[cf.fp_test[k]].id);
        o << "], \"chosen\": " << cf.chosen + 1 << ",\n     \"eligible\": [";
        for (std::size_t c = 0; c < nc; ++c) o << (c ? ", " : "") << (cf.eligible[c] ? "true" : "false");
        o << "],\n     \"train\": [";
        for (std::size_t c = 0; c < nc; ++c) o << (c ? ", " : "") << means(cf.train[c]);
        o << "],\n     \"held_out\": [";
        for (std::size_t c = 0; c < nc; ++c) o << (c ? ", " : "") << means(cf.held_out[c]);
        o << "]}" << (f + 1 < r.per_fold.size() ? "," : "") << "\n";
      }
      o << "  ],\n  \"pooled\": " << means(r.pooled) << ",\n  \"fold_mean\": " << means(r.fold_mean) << "\n}\n";
    });
}

/// What --train-fusion was asked.
struct TrainRequest {
  std::size_t folds = 0;       // 0: no cross-validation
  FusionFit fit;               // --ridge, --train-without, --cue-ridge
  std::vector<double> choose;  // --choose-cue-ridge: the values the --cue-ridge cues are chosen from
  FusionChoiceOptions choice;  // --inner-folds, --fp-margin
  std::string out;
};

/// The candidates of --choose-cue-ridge: the fit with every --cue-ridge value set to one of them
/// (or the fit alone).
std::vector<FusionFit> fit_candidates(const TrainRequest& r) {
  if (r.choose.empty()) return {r.fit};
  std::vector<FusionFit> c;
  for (double v : r.choose) {
    FusionFit f = r.fit;
    for (auto& [name, value] : f.cue_ridge) value = v;
    c.push_back(f);
  }
  return c;
}

std::string cue_ridge_text(const FusionFit& f) {
  std::string t;
  for (const auto& [name, value] : f.cue_ridge) t += (t.empty() ? "" : ",") + name + "=" + value_text(value);
  return t.empty() ? "none" : t;
}

/// --train-fusion: weights on every mesh (written to `out`), and with `folds` their CV. With
/// --choose-cue-ridge the cue ridge is chosen by choose_fusion_fit (an inner cross-validation),
/// on every mesh for the written weights and on each fold's training meshes for the CV, so that
/// the CV's figures are those of the whole procedure. Feature points (fp, may be empty) are never
/// fitted on: they enter the choice (eligibility) and are scored.
void run_train_fusion(const std::vector<GazeItem>& gaze, const std::vector<FeaturePointItem>& fp_items,
                      const MethodSettings& ms, const EvaluationOptions& eo, const TrainRequest& req) {
  if (ms.method != SaliencyMethod::Meshsal) throw OptionError("--train-fusion fits the meshsal method's fusion");
  const std::size_t folds = req.folds;
  if (folds == 1 || folds > gaze.size())
    throw OptionError("--folds " + std::to_string(folds) + ": must be between 2 and the " +
                      std::to_string(gaze.size()) + " meshes");
  if (!req.choose.empty() && req.fit.cue_ridge.empty())
    throw OptionError("--choose-cue-ridge chooses the values of the --cue-ridge cues: name them with --cue-ridge");
  std::vector<FusionSample> samples;
  for (std::size_t i = 0; i < gaze.size(); ++i) {
    log_info("[" + std::to_string(i + 1) + "/" + std::to_string(gaze.size()) + "] " + gaze[i].name + ": cues");
    samples.push_back(fusion_sample(gaze[i], ms, eo));
  }
  std::vector<FeaturePointSample> fps;
  std::vector<double> lee_pct;  // the reference of the feature-point eligibility
  if (!fp_items.empty()) {
    for (std::size_t i = 0; i < fp_items.size(); ++i) {
      log_info("[" + std::to_string(i + 1) + "/" + std::to_string(fp_items.size()) + "] " + fp_items[i].name + ": cues");
      fps.push_back(feature_point_sample(fp_items[i], ms, eo));
    }
    MethodSettings lee = ms;
    lee.method = SaliencyMethod::Lee2005, lee.prior.weight = 0.0;
    for (const auto& r : evaluate_feature_points(fp_items, lee, eo)) lee_pct.push_back(r.scores.percentile);
  }
  const std::vector<FusionFit> cands = fit_candidates(req);
  // the fit chosen on these meshes (the only one without --choose-cue-ridge), and its weights
  auto chosen_fit = [&](const std::vector<std::size_t>& g, const std::vector<std::size_t>& f, FusionChoice* out) {
    std::vector<const FusionSample*> gs;
    for (std::size_t i : g) gs.push_back(&samples[i]);
    if (cands.size() == 1) return std::make_pair(cands[0], fit_fusion(gs, cands[0]));
    if (gs.size() < 2) {  // nothing to cross-validate on: the values as typed
      log_warning("--choose-cue-ridge: a training set of one mesh cannot choose; it takes --cue-ridge as typed");
      return std::make_pair(req.fit, fit_fusion(gs, req.fit));
    }
    std::vector<const FeaturePointSample*> fs;
    std::vector<double> ref;
    for (std::size_t j : f) fs.push_back(&fps[j]), ref.push_back(lee_pct[j]);
    const FusionChoice c = choose_fusion_fit(gs, fs, ref, cands, req.choice);
    if (out) *out = c;
    return std::make_pair(cands[c.chosen], fit_fusion(gs, cands[c.chosen]));
  };
  auto fp_scores = [&](std::size_t j, const std::array<double, kFusionCues>& w) {
    return feature_point_scores(fused_values(fps[j].cues, w), fps[j].vertices);
  };
  std::vector<std::size_t> all(samples.size()), all_fp(fps.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
  for (std::size_t j = 0; j < all_fp.size(); ++j) all_fp[j] = j;
  FusionChoice choice;
  const auto [fit_all, w] = chosen_fit(all, all_fp, &choice);
  if (!choice.inner.empty()) {  // a choice was made (not one mesh alone)
    std::printf("the cue ridge chosen on all %zu meshes by a %zu-fold inner cross-validation%s:\n", samples.size(),
                std::min(req.choice.inner_folds, samples.size()),
                fps.empty() ? "" : " (eligible: a held-out feature-point percentile within --fp-margin of the best, Lee 2005's included)");
    std::printf("\n");
    std::printf("| cue ridge | inner LCC | inner AUC |%s chosen |\n|---|---|---|%s---|\n",
                fps.empty() ? "" : " inner FP percentile | inner FP top 20 % | eligible |", fps.empty() ? "" : "---|---|---|");
    for (std::size_t k = 0; k < cands.size(); ++k) {
      std::printf("| %s | %s | %s |", value_text(req.choose[k]).c_str(), num(choice.inner[k].lcc, 3).c_str(),
                  num(choice.inner[k].auc, 3).c_str());
      if (!fps.empty())
        std::printf(" %s | %s | %s |", num(choice.inner[k].fp_percentile, 3).c_str(),
                    num(choice.inner[k].fp_top, 3).c_str(), choice.eligible[k] ? "yes" : "no");
      std::printf(" %s |\n", k == choice.chosen ? "*" : "");
    }
    if (!fps.empty()) std::printf("\n(the best feature-point percentile: %s)\n", num(choice.fp_best, 3).c_str());
    std::printf("\n");
  }
  write_fusion_weights(w, req.out);
  std::printf("fusion weights fitted on all %zu meshes, cue ridge %s (written to %s):\n", samples.size(),
              cue_ridge_text(fit_all).c_str(), req.out.c_str());
  const auto& names = fusion_cue_names();
  for (int k = 0; k < kFusionCues; ++k) std::printf("  %-24s %+.4f\n", names[std::size_t(k)], w[std::size_t(k)]);
  if (!fps.empty()) {
    double p = 0, t = 0;
    for (std::size_t j = 0; j < fps.size(); ++j) {
      const auto sc = fp_scores(j, w);
      p += sc.percentile / double(fps.size()), t += sc.top_share / double(fps.size());
    }
    std::printf("their feature points (never fitted on%s): percentile %s, top-20 %% share %s\n",
                cands.size() > 1 ? "; they entered the choice of the ridge" : "", num(p, 3).c_str(), num(t, 3).c_str());
  }
  if (folds == 0) return;
  // the baselines on the same meshes, for the per-fold comparison
  MethodSettings curv = ms, lee = ms;
  curv.method = SaliencyMethod::Curvature, lee.method = SaliencyMethod::Lee2005;
  curv.prior.weight = lee.prior.weight = 0.0;
  const auto gc = evaluate_gaze(gaze, curv, eo), gl = evaluate_gaze(gaze, lee, eo);
  const auto fold_of = round_robin_folds(samples.size(), folds);
  const std::size_t fp_folds = std::min(folds, fps.size());
  const auto fp_fold_of = fp_folds ? round_robin_folds(fps.size(), fp_folds) : std::vector<std::vector<std::size_t>>();
  std::vector<double> lcc(samples.size(), kNaN), aucv(samples.size(), kNaN), fpp(fps.size(), kNaN), fpt(fps.size(), kNaN);
  std::printf("\ncross-validation by mesh, %zu folds (%s on the other folds; held-out means):\n\n", folds,
              cands.size() > 1 ? "the cue ridge chosen and the weights fitted" : "weights fitted");
  std::printf("| fold | held-out meshes |%s fusion LCC | fusion AUC | |H| LCC | |H| AUC | Lee LCC | Lee AUC |%s\n",
              cands.size() > 1 ? " cue ridge |" : "", fps.empty() ? "" : " held-out FP meshes | FP percentile | FP top 20 % |");
  std::printf("|---|---|%s---|---|---|---|---|---|%s\n", cands.size() > 1 ? "---|" : "", fps.empty() ? "" : "---|---|---|");
  double sum[6] = {0, 0, 0, 0, 0, 0};
  for (std::size_t f = 0; f < fold_of.size(); ++f) {
    std::vector<std::size_t> train_idx, fp_train, fp_test;
    for (std::size_t g = 0; g < fold_of.size(); ++g)
      if (g != f) train_idx.insert(train_idx.end(), fold_of[g].begin(), fold_of[g].end());
    std::sort(train_idx.begin(), train_idx.end());
    for (std::size_t g = 0; g < fp_folds; ++g)
      (g == f ? fp_test : fp_train).insert((g == f ? fp_test : fp_train).end(), fp_fold_of[g].begin(), fp_fold_of[g].end());
    std::sort(fp_train.begin(), fp_train.end());
    FusionChoice fc;
    const auto [fit_f, wf] = chosen_fit(train_idx, fp_train, &fc);
    if (!fc.inner.empty()) {
      std::string t = "fold " + std::to_string(f + 1) + ": inner LCC / FP percentile per cue ridge:";
      for (std::size_t k = 0; k < cands.size(); ++k)
        t += " " + value_text(req.choose[k]) + " " + num(fc.inner[k].lcc, 3) + "/" + num(fc.inner[k].fp_percentile, 3) +
             (fc.eligible[k] ? "" : "(x)") + (k == fc.chosen ? "*" : "");
      log_info(t + "; best FP " + num(fc.fp_best, 3));
    }
    double m[6] = {0, 0, 0, 0, 0, 0};
    std::string held;
    for (std::size_t i : fold_of[f]) {
      const auto map = fused_map(samples[i], wf);
      const MetricScores sc = score(map, samples[i].ground_truth, &samples[i].areas, eo.metrics);
      lcc[i] = sc.lcc, aucv[i] = sc.auc;
      const double v[6] = {sc.lcc, sc.auc, gc[i].scores.lcc, gc[i].scores.auc, gl[i].scores.lcc, gl[i].scores.auc};
      for (int k = 0; k < 6; ++k) m[k] += v[k] / double(fold_of[f].size());
      held += (held.empty() ? "" : " ") + samples[i].name;
    }
    std::printf("| %zu | %s |", f + 1, held.c_str());
    if (cands.size() > 1) std::printf(" %s |", value_text(fit_f.cue_ridge[0].second).c_str());
    for (int k = 0; k < 6; ++k) std::printf(" %s |", num(m[k], 3).c_str()), sum[k] += m[k] / double(fold_of.size());
    if (!fps.empty()) {
      std::string names_fp;
      std::vector<double> p, t;
      for (std::size_t j : fp_test) {
        const auto sc = fp_scores(j, wf);
        fpp[j] = sc.percentile, fpt[j] = sc.top_share, p.push_back(sc.percentile), t.push_back(sc.top_share);
        names_fp += (names_fp.empty() ? "" : " ") + fps[j].name;
      }
      std::printf(" %s | %s | %s |", names_fp.empty() ? "none" : names_fp.c_str(), num(mean_of(p), 3).c_str(),
                  num(mean_of(t), 3).c_str());
    }
    std::printf("\n");
  }
  std::printf("| mean of the folds | |%s", cands.size() > 1 ? " |" : "");
  for (int k = 0; k < 6; ++k) std::printf(" %s |", num(sum[k], 3).c_str());
  std::printf("\n\nper mesh (held out):\n| mesh | fusion LCC | fusion AUC | |H| LCC | |H| AUC | Lee LCC | Lee AUC |\n|---|---|---|---|---|---|---|\n");
  double pooled[2] = {0, 0};
  for (std::size_t i = 0; i < samples.size(); ++i) {
    std::printf("| %s | %s | %s | %s | %s | %s | %s |\n", samples[i].name.c_str(), num(lcc[i], 3).c_str(),
                num(aucv[i], 3).c_str(), num(gc[i].scores.lcc, 3).c_str(), num(gc[i].scores.auc, 3).c_str(),
                num(gl[i].scores.lcc, 3).c_str(), num(gl[i].scores.auc, 3).c_str());
    pooled[0] += lcc[i] / double(samples.size()), pooled[1] += aucv[i] / double(samples.size());
  }
  std::printf("\ncross-validated fusion over the %zu held-out meshes: LCC %s, AUC %s\n", samples.size(),
              num(pooled[0], 3).c_str(), num(pooled[1], 3).c_str());
  if (!fps.empty()) {
    std::printf("\nfeature points, held out (each mesh scored with the weights of the fold that held it out):\n\n"
                "| mesh | percentile | top 20 %% | Lee 2005 percentile |\n|---|---|---|---|\n");
    for (std::size_t j = 0; j < fps.size(); ++j)
      std::printf("| %s | %s | %s | %s |\n", fps[j].name.c_str(), num(fpp[j], 3).c_str(), num(fpt[j], 3).c_str(),
                  num(lee_pct[j], 3).c_str());
    std::printf("\ncross-validated feature points over the %zu held-out meshes: percentile %s, top-20 %% share %s "
                "(Lee 2005: %s)\n", fps.size(), num(mean_of(fpp), 3).c_str(), num(mean_of(fpt), 3).c_str(),
                num(mean_of(lee_pct), 3).c_str());
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Scores per-vertex saliency maps against a per-vertex ground truth: LCC (Pearson, and\n"
               "area-weighted), AUC (top 20 % of the ground truth as positives), NSS and KLD\n"
               "(meshsal/metrics.h). Single map: meshsal-eval MAP GT. Dataset: meshsal-eval --dataset DIR.\n"
               "Feature points: meshsal-eval --featurepoints FP --meshes MESHES (each point's percentile in\n"
               "the map, ties half, and the share of points in the map's top 20 %, ties included).\n"
               "Cross-validation by mesh: meshsal-eval --dataset DIR --folds K --candidates FILE [--featurepoints\n"
               "FP --meshes MESHES]: meshes sorted by name, mesh i in fold i mod K; each fold's option set is\n"
               "chosen on the other folds' meshes by mean LCC, mean AUC breaking a tie (with feature points:\n"
               "among the sets whose mean feature-point percentile there is within --fp-margin of the best)\n"
               "and scored on the held-out fold (docs/evaluation.md).",
               "meshsal-eval"};
  std::string map_path, gt_path, mesh_path, property = props::saliency.name, dataset, csv, json;
  std::string featurepoints, meshes_dir, candidates;
  std::vector<std::string> only;
  std::size_t folds = 0;
  std::string train;
  std::vector<std::string> train_without, cue_ridge_flags;
  double ridge = 1.0;
  TrainRequest treq;
  cli::CommonOptions common;
  Settings s;
  EvaluationOptions eo;
  CrossValidationOptions co;
  app.add_option("MAP", map_path, "Map: .om (--property), .ply (vertex quality) or .txt (one value a line)");
  app.add_option("GT", gt_path, "Ground truth .txt, one value per input vertex, nan = no value");
  app.add_option("--mesh", mesh_path, "Mesh of the map (for the area-weighted LCC of a .txt map)");
  app.add_option("--property", property, "Float vertex property of a .om map")->capture_default_str();
  app.add_option("--dataset", dataset, "Folder with meshes/<name>.obj and per_vertex/<name>_fixation_time.txt");
  cli::add_method_option(app, s.method);
  app.add_option("--csv", csv, "Dataset mode: also write the table as CSV");
  app.add_option("--json", json, "Dataset mode: also write the table as JSON");
  app.add_option("--cache", eo.cache,
                 "Dataset mode, meshsal: keep/reuse each mesh's describe+segment result in this folder "
                 "(<name>.<key>.segment.om, the key a hash of the version, every describe and segment "
                 "option value, the flags typed and the input's size)");
  app.add_option("--only", only, "Dataset mode: just these meshes (names without .obj, in this order)")
      ->delimiter(',');
  app.add_flag("--diagnose", eo.diagnose,
               "Dataset mode, meshsal: also score the intermediate maps (descriptor distinctiveness, "
               "S_b, S_f before smoothing, a patch oracle) and the seeds");
  app.add_option("--positive-fraction", eo.metrics.positive_fraction,
                 "AUC/NSS positives: this top fraction of the ground truth")
      ->capture_default_str()
      ->check(cli::between(0.0, 1.0));
  app.add_option("--featurepoints", featurepoints,
                 "Folder with vts/<id>.vts (lines 'vertex_index x y z', 0-based into psb_<id>_*.off of --meshes)");
  app.add_option("--meshes", meshes_dir, "With --featurepoints: the folder of the psb_<id>_*.off meshes");
  app.add_option("--folds", folds,
                 "With --dataset and --candidates: cross-validation by mesh in K folds (2 <= K <= meshes; "
                 "K = meshes is leave one out)");
  app.add_option("--candidates", candidates,
                 "With --folds: a file of option sets, one a line (method and stage flags, e.g. "
                 "'--method curvature'; empty lines and '#' comments skipped), each starting from the "
                 "command line's values");
  app.add_option("--fp-margin", co.fp_margin,
                 "With --folds and --featurepoints: a set is eligible for a fold's choice when its mean "
                 "feature-point percentile on the training feature-point meshes is within this of the best")
      ->capture_default_str()
      ->check(cli::non_negative());
  app.add_option("--train-fusion", train,
                 "With --dataset: fit the fusion's weights (fusion.h) on every mesh and write them to "
                 "this file; with --folds K also their cross-validation (weights fitted on the other "
                 "folds, scored on each held-out fold, beside |H| and Lee 2005)");
  app.add_option("--ridge", ridge, "--train-fusion: ridge added to the normal equations")
      ->capture_default_str()
      ->check(cli::non_negative());
  app.add_option("--train-without", train_without,
                 "--train-fusion: leave these cues out of the fit (weight 0), e.g. spread_curvature "
                 "for the built-in weights (fusion.h)")
      ->delimiter(',');
  app.add_option("--cue-ridge", cue_ridge_flags,
                 "--train-fusion: NAME=VALUE, a further ridge on that cue's weight only (the built-in "
                 "weights: protrusion and coarse_protrusion, the value chosen by --choose-cue-ridge, "
                 "fusion.h)")
      ->delimiter(',');
  app.add_option("--choose-cue-ridge", treq.choose,
                 "--train-fusion: choose the --cue-ridge cues' value among these (one value for all of "
                 "them) by an inner cross-validation by mesh, with the feature points' eligibility when "
                 "--featurepoints is given, on every mesh and within each --folds training set "
                 "(docs/evaluation.md)")
      ->delimiter(',')
      ->check(cli::non_negative());
  app.add_option("--inner-folds", treq.choice.inner_folds,
                 "--choose-cue-ridge: folds of the inner cross-validation (at most the training meshes)")
      ->capture_default_str()
      ->check(cli::at_least(2));
  add_stage_options(app, s);
  cli::add_common_options(app, common);
  return cli::run(app, argc, argv, [&] {
    cli::apply_common_options(common);
    const std::string salt = typed_flags(app);
    const MethodSettings ms = method_settings(s, salt);
    const bool cv = (folds > 0 && train.empty()) || !candidates.empty();
    if (!featurepoints.empty() != !meshes_dir.empty()) throw OptionError("--featurepoints and --meshes go together");
    if (!train_without.empty() && train.empty()) throw OptionError("--train-without goes with --train-fusion");
    if (!cue_ridge_flags.empty() && train.empty()) throw OptionError("--cue-ridge goes with --train-fusion");
    if (!treq.choose.empty() && train.empty()) throw OptionError("--choose-cue-ridge goes with --train-fusion");
    std::vector<std::pair<std::string, double>> cue_ridge;
    for (const std::string& f : cue_ridge_flags) {
      const auto eq = f.find('=');
      double value = 0;
      std::size_t used = 0;
      try {
        if (eq != std::string::npos) value = std::stod(f.substr(eq + 1), &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (eq == std::string::npos || eq == 0 || used == 0 || used != f.size() - eq - 1)
        throw OptionError("--cue-ridge " + f + ": expected NAME=VALUE");
      if (fusion_cue_index(f.substr(0, eq)) < 0)
        throw OptionError("--cue-ridge " + f + ": no cue '" + f.substr(0, eq) + "'");
      if (!(value >= 0) || !std::isfinite(value)) throw OptionError("--cue-ridge " + f + ": the ridge must be >= 0");
      cue_ridge.emplace_back(f.substr(0, eq), value);
    }
    if (!dataset.empty() || !featurepoints.empty() || cv || !train.empty()) {
      if (!map_path.empty() || !gt_path.empty()) throw OptionError("--dataset and --featurepoints take no MAP or GT");
      // Dataset mode shows its per-mesh progress unless --quiet.
      if (!common.quiet && log_level() < LogLevel::Info) set_log_level(LogLevel::Info);
      if (!train.empty()) {
        if (dataset.empty() || !candidates.empty() || eo.diagnose)
          throw OptionError("--train-fusion takes --dataset (and --folds for its cross-validation, --featurepoints "
                            "and --meshes for the feature points), nothing else");
        treq.folds = folds, treq.out = train;
        treq.fit.ridge = ridge, treq.fit.held_at_zero = train_without, treq.fit.cue_ridge = cue_ridge;
        treq.choice.fp_margin = co.fp_margin, treq.choice.metrics = eo.metrics;
        const auto fp_items = featurepoints.empty() ? std::vector<FeaturePointItem>{}
                                                    : featurepoint_dataset(featurepoints, meshes_dir);
        run_train_fusion(gaze_dataset(dataset, only), fp_items, ms, eo, treq);
        return;
      }
      if (cv) {
        if (folds == 0 || candidates.empty() || dataset.empty())
          throw OptionError("cross-validation needs --dataset, --folds and --candidates");
        if (eo.diagnose) throw OptionError("--diagnose belongs to --dataset without --folds");
        CvInput in;
        in.gaze = gaze_dataset(dataset, only);
        if (folds < 2 || folds > in.gaze.size())
          throw OptionError("--folds " + std::to_string(folds) + ": must be between 2 and the " +
                            std::to_string(in.gaze.size()) + " meshes (" + std::to_string(in.gaze.size()) +
                            " = leave one out)");
        co.folds = folds;
        if (!featurepoints.empty()) in.fp = featurepoint_dataset(featurepoints, meshes_dir);
        in.candidates = read_candidates(candidates, s, salt);
        for (std::size_t c = 0; c < in.candidates.size(); ++c) {
          log_info("candidate " + std::to_string(c + 1) + "/" + std::to_string(in.candidates.size()) + ": " +
                   in.candidates[c].text);
          const MethodSettings& cs = in.candidates[c].settings;
          const auto g = evaluate_gaze(in.gaze, cs, eo);
          const auto f = in.fp.empty() ? std::vector<FeaturePointEvaluation>{} : evaluate_feature_points(in.fp, cs, eo);
          in.scores.push_back(candidate_scores(g, f));
        }
        run_cv(in, co, csv, json);
        return;
      }
      if (!featurepoints.empty()) {
        if (!dataset.empty())
          throw OptionError("--featurepoints with --dataset is the cross-validation (--folds and --candidates)");
        if (eo.diagnose) throw OptionError("--diagnose belongs to --dataset");
        run_featurepoints(featurepoint_dataset(featurepoints, meshes_dir), ms, eo, csv, json);
        return;
      }
      run_dataset(dataset, only, ms, eo, csv, json);
      return;
    }
    if (map_path.empty() || gt_path.empty()) throw OptionError("MAP and GT are required (or --dataset DIR)");
    if (!csv.empty() || !json.empty()) throw OptionError("--csv and --json belong to --dataset mode");
    if (s.prior.enabled()) throw OptionError("--height-prior belongs to --dataset mode (or to meshsal, which writes the map)");
    const LoadedMap m = load_map(map_path, property, mesh_path);
    const std::vector<double> gt = read_values_txt(gt_path);
    const MetricScores sc = score(m.values, gt, m.areas.empty() ? nullptr : &m.areas, eo.metrics);
    std::printf("vertices %zu\nscored %zu\npositives %zu\nLCC %s\nLCC_area %s\nAUC %s\nNSS %s\nKLD %s\n",
                m.values.size(), sc.scored, sc.positives, num(sc.lcc, 6).c_str(),
                m.areas.empty() ? "n/a" : num(sc.lcc_weighted, 6).c_str(), num(sc.auc, 6).c_str(),
                num(sc.nss, 6).c_str(), num(sc.kld, 6).c_str());
  });
}
