// meshsal-viewpoint IN OUT.png: the camera direction that shows the most of the saliency map
// (viewpoint.h), drawn as meshsal-render draws one view; --json prints it, --top K gives the K
// best distinct views as a contact sheet.
#include "cli.h"

#include "job.h"
#include "options_render.h"

#include <meshsal/error.h>
#include <meshsal/io.h>
#include <meshsal/log.h>
#include <meshsal/properties.h>
#include <meshsal/render.h>
#include <meshsal/viewpoint.h>

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

namespace {

using namespace meshsal;

std::string json_number(double x) {
  if (!std::isfinite(x)) return "null";
  char s[40];
  std::snprintf(s, sizeof s, "%.12g", x);
  return s;
}

std::string json_string(const std::string& text) {
  std::string out = "\"";
  for (unsigned char c : text) {
    if (c == '"' || c == '\\') out += '\\', out += static_cast<char>(c);
    else if (c < 0x20) {
      char e[8];
      std::snprintf(e, sizeof e, "\\u%04x", c);
      out += e;
    } else out += static_cast<char>(c);
  }
  return out + "\"";
}

std::string json_vec(const Vec3& v) {
  return "[" + json_number(v[0]) + ", " + json_number(v[1]) + ", " + json_number(v[2]) + "]";
}

std::string view_json(const View& v, const std::string& property, int rank) {
  return "{\"rank\": " + std::to_string(rank) + ", \"eye\": " + json_vec(v.eye) +
         ", \"up\": " + json_vec(v.up) + ", \"visible_saliency\": " + json_number(v.visible_saliency) +
         ", \"visible_fraction\": " + json_number(v.visible_fraction) +
         ", \"azimuth\": " + json_number(v.azimuth) + ", \"elevation\": " + json_number(v.elevation) +
         ", \"property\": " + json_string(property) + "}";
}

/// The layout of a contact sheet of `sheet.views` views; OptionError when its views are too small.
RenderLayout check_sheet(const RenderOptions& sheet) {
  const RenderLayout layout = render_layout(sheet, !sheet.property.empty());
  for (const PixelRect& cell : layout.views)
    if (cell.width < 16 || cell.height < 16)
      throw OptionError("--top " + std::to_string(sheet.views) + " leaves views of " +
                        std::to_string(cell.width) + "x" + std::to_string(cell.height) +
                        " pixels, below 16: raise --width/--height or lower --top");
  return layout;
}

/// The K views in the grid meshsal-render uses for K views, under one legend strip.
Image contact_sheet(const Mesh& mesh, const std::vector<View>& views, const RenderOptions& base, UpAxis up) {
  RenderOptions sheet = base;
  sheet.views = static_cast<int>(views.size());
  sheet.supersample = 1;  // (its own views are replaced below; only its legend strip is kept)
  sheet.labels = false;
  const RenderLayout layout = check_sheet(sheet);
  Image image = render(mesh, sheet);
  for (std::size_t k = 0; k < views.size(); ++k) {
    const PixelRect& cell = layout.views[k];
    RenderOptions one = render_options_for(views[k], base, up);
    one.width = cell.width, one.height = cell.height;
    one.colorbar = false, one.labels = false;
    const Image part = render(mesh, one);
    for (int y = 0; y < cell.height; ++y)
      std::copy_n(&part.rgb[3 * static_cast<std::size_t>(y) * part.width], 3 * static_cast<std::size_t>(cell.width),
                  &image.rgb[3 * (static_cast<std::size_t>(cell.y + y) * image.width + cell.x)]);
  }
  return image;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Chooses the camera direction that shows the most of the saliency map (the sum over\n"
               "the visible surface of map x projected area, Lee et al. 2005 \xC2\xA7" "6) and draws that\n"
               "view to a PNG. The map is -p/--property (default meshsal.saliency, from meshsal or\n"
               "meshsal-smooth; when the input lacks it, the whole job of `meshsal` computes it with the\n"
               "flags below).",
               "meshsal-viewpoint"};
  std::string input, output;
  cli::CommonOptions common;
  cli::JobOptions job;
  ViewpointOptions vo;
  bool json = false, shaded = false;
  cli::add_input_output(app, input, output,
                        "Output .png file: the best view, or with --top K a contact sheet of the K "
                        "views (best first, row by row); - for stdout");
  auto* g = app.add_option_group("viewpoint", "Best view (viewpoint.h, docs/viewpoint.md)");
  g->add_flag("--json", json,
              "Print the view on stdout as one JSON object (eye: unit vector from the mesh's centre "
              "towards the camera, up, visible_saliency, visible_fraction, azimuth, elevation); "
              "with --top, a JSON list of them, best first");
  auto* top = g->add_option("--top", vo.top,
                            "The K best views, pairwise at least --min-angle apart, as a contact "
                            "sheet (and a JSON list)")
                  ->capture_default_str()
                  ->check(cli::between(1, 64));
  g->add_option("--candidates", vo.candidates, "Directions of the Fibonacci sphere scored before the local refinement")
      ->capture_default_str()
      ->check(cli::between(1, 100000));
  g->add_option("--min-angle", vo.min_angle, "Degrees between any two of the --top views")
      ->capture_default_str()
      ->check(cli::between(0.0, 179.0));
  g->add_option("--resolution", vo.resolution, "Side of the id buffer that measures visibility, in samples")
      ->capture_default_str()
      ->check(cli::between(16, 4096));
  g->add_flag("!--no-refine", vo.refine, "Keep the best candidate direction as it is (no local pattern search)");
  g->add_flag("--shaded", shaded, "Draw the view as a plain shaded surface instead of the map's colours");
  cli::add_job_options(app, job);
  app.get_option("-p")->description(
      "The map: a float vertex property (when it is meshsal.saliency and the input lacks it, the "
      "whole job computes it); also the picture's colours unless --shaded");
  // This tool chooses the camera and writes one picture: the job's and render's camera and
  // picture flags are hidden from --help and refused.
  const std::vector<std::string> refused = {"--render", "--views", "--azimuth", "--elevation"};
  for (const std::string& name : refused) app.get_option(name)->group("");
  cli::add_common_options(app, common);
  return cli::run(app, argc, argv, [&] {
    for (const std::string& name : refused)
      if (app.count(name) > 0)
        throw OptionError(name + " is not an option of meshsal-viewpoint (it chooses the camera)");
    cli::apply_common_options(common);
    if (output != "-" && format_of(output) != "png") throw OptionError("OUTPUT must be a .png file or -");
    if (output == "-" && json) throw OptionError("--json prints on stdout: OUTPUT must be a file, not -");
    if (output == "-" && ::isatty(STDOUT_FILENO))
      throw IOError("refusing to write a PNG to a terminal (redirect stdout or name a file)");
    cli::finish_job_options(app, job);
    const std::string property = job.render.property;
    if (property.empty()) throw OptionError("--property must name the map (a float vertex property)");
    if (vo.top > 1) {  // (before the work: the sheet's views must be big enough)
      RenderOptions sheet = job.render;
      sheet.views = vo.top;
      check_sheet(sheet);
    }
    const FusionOptions fusion_options = job.fusion.resolved();  // a bad weights file fails first
    Timer t;
    Mesh mesh;
    read_mesh(input, mesh);
    log_info("read " + std::to_string(mesh.n_vertices()) + " vertices, " +
             std::to_string(mesh.n_faces()) + " faces in " + std::to_string(t.seconds()) + " s");
    if (property == props::saliency.name && !props::find(mesh, props::saliency) &&
        !props::stored_type(mesh, props::Entity::Vertex, property)) {
      log_info("the input has no meshsal.saliency: computing it with the whole job");
      Timer j;
      cli::run_job(mesh, job, fusion_options);
      log_info("map computed in " + std::to_string(j.seconds()) + " s");
    }
    const std::vector<double> map = vertex_map(mesh, property);
    vo.up = job.render.up;
    Timer s;
    const ViewpointResult result = best_views(mesh, map, vo);
    log_info("best view searched in " + std::to_string(s.seconds()) + " s");
    RenderOptions ro = job.render;
    if (shaded) ro.property.clear();
    const Image image = result.views.size() > 1 ? contact_sheet(mesh, result.views, ro, vo.up)
                                                : render(mesh, render_options_for(result.views[0], ro, vo.up));
    write_png(image, output);
    if (json) {
      std::string text;
      if (top->count() > 0) {
        text = "[";
        for (std::size_t k = 0; k < result.views.size(); ++k)
          text += (k ? ",\n " : "") + view_json(result.views[k], property, static_cast<int>(k) + 1);
        text += "]";
      } else {
        text = view_json(result.views[0], property, 1);
      }
      std::cout << text << "\n" << std::flush;
    }
  });
}
