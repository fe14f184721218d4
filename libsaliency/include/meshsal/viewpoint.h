// meshsal/viewpoint.h: the camera direction that shows the most of a saliency map (Lee, Varshney,
// Jacobs 2005, §6: the view that maximises the visible saliency). docs/viewpoint.md has the
// choices and the measurements.
//
// Visible saliency of a view with unit eye direction e (from the framed centre towards the camera):
//     V(e) = ∫ over the surface visible from e of  m · |n·e| dA  ≈  (1/s²) Σ_samples m_f(sample)
// i.e. the map times the projected area, summed over what the camera sees. It is measured on an
// id buffer: the mesh is drawn by an orthographic camera looking along −e into a square buffer of
// `resolution`² samples (one at each sample's centre) that frames the same sphere as
// meshsal::render (the faces' vertices' bounding box centre, 1.05 × the bounding radius), hidden
// surfaces removed with a depth buffer (two-sided: the inside of an open mesh is seen and hides
// what is behind it; a tie in depth keeps the face drawn first, the lower index). Each sample
// showing face f adds m_f, the mean of f's three vertex values (a non-finite value counts as 0);
// 1/s² is a sample's area in mesh units² (s = resolution / (2 · 1.05 · radius) samples per unit).
// V is in mesh units² × map units; V / ∫ m dA (`visible_fraction`) is in [0, 1] for a
// non-negative map (the projected area of a face is at most its area).
//
// The search: `candidates` directions of a Fibonacci sphere (i = 0..n-1: z = 1 − (2i + 1)/n,
// longitude i·π(3 − √5), about the file's z axis), all scored; the best (ties: the lower index) is
// then refined by a pattern search on the sphere: from step δ = √(4π/n) (the candidates' spacing),
// the 8 directions at angle δ around the current one (bearings k·45° in the tangent basis below)
// are scored, the best of them taken when it is strictly better (ties: lower k), else δ is
// halved, until δ < 0.25° or 40 rounds. `top` > 1: the next view starts from the best candidate at
// least `min_angle` from every view already chosen (after its refinement), and its refinement
// never moves closer than `min_angle` to them, so the views are pairwise ≥ `min_angle` apart.
//
// A view's up vector: the projection of the mesh's up axis (`up`, default +y, the file's
// coordinates) onto the image plane, exactly as meshsal::render's camera for the same azimuth and
// elevation (RenderOptions' convention: eye = cos(el)·(cos(az)·F + sin(az)·R) + sin(el)·U, with U
// the up axis, R = +x (+y when U is ±x) and F = R × U). When the eye is along ±U (|cos el| <
// 1e-9) the azimuth is taken as 0: up is −F looking down and +F looking up.
//
// Deterministic: the same mesh, map and options give the same bits whatever the thread count
// (candidates are scored in parallel, each by one thread into its own buffers, and every
// reduction is over a fixed order).
#pragma once

#include <meshsal/geometry.h>  // UpAxis
#include <meshsal/mesh.h>
#include <meshsal/render.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace meshsal {

struct ViewpointOptions {
  int candidates = 500;      ///< Fibonacci-sphere directions scored, [1, 100000]
  bool refine = true;        ///< pattern search around each chosen candidate (see above)
  int resolution = 128;      ///< id-buffer side in samples, [16, 4096]
  int top = 1;               ///< distinct views wanted, [1, 64]; fewer when the sphere has no
                             ///< more directions `min_angle` apart (a warning says so)
  double min_angle = 30.0;   ///< degrees between any two of the top views, [0, 180)
  UpAxis up = UpAxis::PosY;  ///< the mesh's up axis; a view's up vector is its projection
};

/// One camera direction.
struct View {
  Vec3 eye = Vec3(0, 0, 1);    ///< unit, from the framed centre towards the camera
  Vec3 up = Vec3(0, 1, 0);     ///< unit, the picture's up direction (orthogonal to eye)
  Vec3 right = Vec3(1, 0, 0);  ///< unit, the picture's right direction (= up × eye)
  double azimuth = 0.0;        ///< degrees: RenderOptions::azimuth of this camera
  double elevation = 0.0;      ///< degrees in [-90, 90]: RenderOptions::elevation
  double visible_saliency = 0.0;  ///< V(eye), mesh units² × map units
  double visible_fraction = 0.0;  ///< V / ∫ m dA (0 when ∫ m dA <= 0)
  int candidate = -1;          ///< Fibonacci index the search started from (-1: not searched)
};

struct ViewpointResult {
  std::vector<View> views;      ///< best first, pairwise >= min_angle apart
  double total_saliency = 0.0;  ///< ∫ m dA over the whole surface (face means × areas)
  Vec3 center = Vec3(0, 0, 0);  ///< the framed sphere's centre (as meshsal::render frames it)
  double radius = 0.0;          ///< the mesh's bounding radius about it (render adds its 5 %)
  std::size_t evaluations = 0;  ///< views scored
};

/// The per-vertex values of a float or double vertex property (mesh vertex order). Throws
/// InputError when it is absent (the message lists the vertex properties present) or not a
/// number per vertex.
std::vector<double> vertex_map(const Mesh& mesh, const std::string& property);

/// The best `top` views of the map (one value per mesh vertex). Throws OptionError for options out
/// of range, InputError for a mesh without faces, with non-finite points, or a map whose size is
/// not the mesh's vertex count. Warns when the map is zero on every face (every view scores 0).
ViewpointResult best_views(const Mesh& mesh, const std::vector<double>& map,
                           const ViewpointOptions& options = {});

/// V(e) for each of `eyes` (normalised here; zero vectors are an OptionError), at
/// `options.resolution`; `options.up` orients the buffer (which changes only the sampling).
std::vector<double> visible_saliency(const Mesh& mesh, const std::vector<double>& map,
                                     const std::vector<Vec3>& eyes,
                                     const ViewpointOptions& options = {});

/// Per mesh vertex: 1 when some sample of the id buffer from `eye` shows one of its faces.
std::vector<std::uint8_t> visible_vertices(const Mesh& mesh, const Vec3& eye,
                                           const ViewpointOptions& options = {});

/// The n directions of the Fibonacci sphere the search scores (n >= 1).
std::vector<Vec3> fibonacci_sphere(int n);

/// The camera of a direction (normalised here): azimuth, elevation, up and right as described
/// above; scores left 0.
View view_of(const Vec3& eye, UpAxis up = UpAxis::PosY);

/// `base` set to draw this one view: views = 1, its azimuth and elevation, `up`.
RenderOptions render_options_for(const View& view, RenderOptions base, UpAxis up);

/// Angle between two directions, degrees.
double angle_degrees(const Vec3& a, const Vec3& b);

}  // namespace meshsal
