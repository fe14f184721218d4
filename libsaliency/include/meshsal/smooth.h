// meshsal/smooth.h: the smooth stage, patch saliency spread to a per-vertex map (paper §4.6's
// "Laplacian-based smoothing"; the paper gives no details, see docs/saliency.md).
//
// Starts from the piecewise-constant map s0(v) = `meshsal.saliency_foreground` and writes
// `meshsal.saliency`, min-max normalised to [0,1] (all 0 when the map is constant).
//
// Explicit (default): k times s ← D⁻¹(Adj + I)·s, every vertex averaged with its 1-ring and
// itself (the Tao/Song group's toolbox). The iteration count follows the patch size: a lazy walk
// of k such steps on a regular triangulation (valence 6) moves a value by about h·sqrt(6k/7)
// (h = edge length), and a patch of m vertices (area m·(√3/2)·h²) has a radius of about
// h·sqrt(m·√3/(2π)); equating the two at `spread` patch radii gives
//     k = ceil(spread² · m · 7√3/(12π)) ≈ ceil(spread² · m / 3.1),   m = mean vertices per patch,
// which keeps the smoothing the same physical width when the mesh is refined.
//
// Implicit: one backward-Euler heat step (M + t·L)·s = M·s0 with lumped mass M (a third of the
// incident triangles' areas) and the cotangent Laplacian L. Cotangents are clamped to
// [−19.1, 19.1] (angles of 3° to 177°, as pmp-library does) and edge weights to ≥ 0, so that
// degenerate triangles cannot give NaN and the system stays an M-matrix (no new extrema). The time
// matches the explicit rule's width: the kernel's second moment 4t equals (spread · r_p)²,
//     t = spread² · r_p² / 4,   r_p = sqrt(mean patch area / π).
// Isolated vertices keep their patch value in both.
#pragma once

#include <meshsal/mesh.h>

namespace meshsal {

enum class SmoothMethod {
  Explicit,  ///< iterated 1-ring averaging (default)
  Implicit,  ///< one implicit heat step with the cotangent Laplacian
};

enum class SmoothSolver {
  ConjugateGradient,  ///< Jacobi-preconditioned CG (fastest on large meshes; default)
  Cholesky,           ///< CHOLMOD supernodal Cholesky
};

struct SmoothOptions {
  SmoothMethod method = SmoothMethod::Explicit;  ///< explicit averaging or implicit heat step
  double spread = 1.0;     ///< smoothing width in patch radii (both methods)
  int iterations = 0;      ///< explicit: averaging steps; 0 = from the patch size (see above)
  double time = 0.0;       ///< implicit: t in mesh units²; 0 = from the patch size (see above)
  SmoothSolver solver = SmoothSolver::ConjugateGradient;  ///< implicit: linear solver
  bool normalise = true;   ///< min-max normalise the result to [0,1]
};

struct SmoothResult {
  double mean_patch_vertices = 0.0;  ///< m of the iteration rule
  double patch_radius = 0.0;         ///< r_p of the time rule (mesh units)
  int iterations = 0;                ///< explicit steps taken (0 for implicit)
  double time = 0.0;                 ///< implicit t used (0 for explicit)
  double min_value = 0.0;            ///< the smoothed map's range before normalisation
  double max_value = 0.0;
};

/// Runs the stage on a mesh carrying `meshsal.saliency_foreground` and `meshsal.patch`
/// (MissingPropertyError naming the stage to run first otherwise); writes `meshsal.saliency`,
/// keeps every other property, stores `meshsal.run.smooth`. Deterministic for any thread count.
/// Throws OptionError on invalid options, InputError when the input map is not finite,
/// SolverError if the implicit solve fails.
SmoothResult smooth(Mesh& mesh, const SmoothOptions& options = {});

/// The explicit rule's iteration count for a mean patch size of m vertices and a spread.
int smoothing_iterations(double mean_patch_vertices, double spread);

/// The explicit rule's step, `iterations` times: each vertex's value becomes the mean of its own
/// and its 1-ring neighbours' (s ← D⁻¹(Adj + I)·s); `s` has one value per mesh vertex.
void explicit_smoothing(const Mesh& mesh, std::vector<double>& s, int iterations);

}  // namespace meshsal
