// meshsal-simplify IN OUT: saliency-guided quadric decimation (meshsal/simplify.h). The map is the
// input's meshsal.saliency when it has one (a .om from meshsal or meshsal-smooth); otherwise the
// whole job of `meshsal` (apps/job.h) computes it first, with the same flags.
#include "cli.h"

#include "job.h"
#include "options_simplify.h"

#include <meshsal/error.h>
#include <meshsal/export.h>
#include <meshsal/io.h>
#include <meshsal/log.h>
#include <meshsal/properties.h>
#include <meshsal/simplify.h>

#include <charconv>
#include <ostream>
#include <sstream>
#include <string>

namespace {
using namespace meshsal;

void check_simplify_output(const std::string& output) {
  const std::string f = format_of(output);
  if (f != "obj" && f != "off" && f != "ply" && f != "om")
    throw OptionError("OUTPUT must end in .obj, .off, .ply or .om (or be - for .om on stdout)");
}

bool has_float_map(const Mesh& mesh) {
  OpenMesh::VPropHandleT<float> h;
  return mesh.get_property_handle(h, props::saliency.name);
}

void append_number(std::string& b, double x) {
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, x);  // shortest exact
  b.append(buf, res.ptr);
}

// OBJ or OFF: the output's file vertices (the copies at non-manifold spots folded back onto them).
void write_polygon_file(const Mesh& mesh, const std::string& path, bool obj) {
  const std::size_t n = source_vertex_count(mesh);
  OpenMesh::VPropHandleT<int> hs;
  const bool mapped = mesh.get_property_handle(hs, props::source_vertex.name);
  write_atomically(path, [&](std::ostream& out) {
    std::string b;
    b.reserve(n * 40 + mesh.n_faces() * 24);
    if (obj) b += "# written by meshsal-simplify\n";
    else b += "OFF\n" + std::to_string(n) + " " + std::to_string(mesh.n_faces()) + " 0\n";
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3& p = mesh.point(Mesh::VertexHandle(static_cast<int>(i)));
      if (obj) b += "v ";
      for (int k = 0; k < 3; ++k) {
        append_number(b, p[k]);
        b += k < 2 ? ' ' : '\n';
      }
    }
    for (auto f : mesh.faces()) {
      b += obj ? "f" : "3";
      for (auto v : mesh.fv_range(f)) {
        const int s = mapped ? mesh.property(hs, v) : v.idx();
        b += ' ';
        b += std::to_string(obj ? s + 1 : s);
      }
      b += '\n';
    }
    out.write(b.data(), static_cast<std::streamsize>(b.size()));
  });
}

void write_output(const Mesh& mesh, const std::string& output) {
  const std::string f = format_of(output);
  if (f == "om") {
    write_mesh(mesh, output);
  } else if (f == "ply") {
    PlyExport ply;
    if (has_float_map(mesh)) {
      ply.color_property = ply.quality_property = props::saliency.name;
      ply.map = ColorMap::Viridis;
      ply.lo = 0.0, ply.hi = 1.0;
    }
    write_ply(mesh, output, ply);
  } else {
    write_polygon_file(mesh, output, f == "obj");
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Simplifies a mesh by quadric decimation (OpenMesh's Decimater) guided by its saliency\n"
               "map: each vertex's quadric is amplified by 1 + W*s (s the map in [0,1]), so that\n"
               "salient parts keep more vertices; no collapse makes the mesh non-manifold or flips\n"
               "a face. The map is the input's meshsal.saliency when it has one (a .om from meshsal\n"
               "or meshsal-smooth), else it is computed first by the whole job, whose flags follow.\n"
               "OUTPUT by extension: .obj, .off, .ply (the map as viridis colours + quality), .om\n"
               "(the map and every float vertex map; - for .om on stdout).",
               "meshsal-simplify"};
  std::string input, output;
  cli::CommonOptions common;
  SimplifyOptions opt;
  cli::JobOptions job;
  cli::add_input_output(app, input, output, "Output .obj, .off, .ply or .om file, - for .om on stdout");
  cli::add_simplify_options(app, opt);
  cli::add_job_options(app, job);
  cli::add_common_options(app, common);
  return cli::run(app, argc, argv, [&] {
    cli::apply_common_options(common);
    check_simplify_output(output);
    cli::check_output_target(output);
    cli::finish_job_options(app, job);
    const FusionOptions fusion_options = job.fusion.resolved();  // a bad weights file fails before the work
    Timer total;
    Mesh mesh;
    read_mesh(input, mesh);
    simplify_target_faces(opt, static_cast<int>(mesh.n_faces()));  // an impossible target fails first
    const std::string f = format_of(output);
    if (!has_float_map(mesh) && (opt.saliency_weight > 0.0 || f == "om" || f == "ply" || !job.picture.empty())) {
      log_info("meshsal-simplify: the input has no meshsal.saliency; computing it (the whole job)");
      cli::run_job(mesh, job, fusion_options);
    }
    const SimplifyResult r = simplify(mesh, opt);
    write_output(mesh, output);
    cli::render_job_picture(mesh, job);
    std::ostringstream msg;
    msg << "meshsal-simplify: " << r.input_faces << " -> " << r.output_faces << " faces ("
        << r.output_vertices << " vertices), decimation " << r.seconds << " s, total " << total.seconds()
        << " s";
    log_info(msg.str());
  });
}
