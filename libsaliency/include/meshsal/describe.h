// meshsal/describe.h: the describe stage, per-vertex Zernike descriptors (Maximo et al. 2011).
//
// For every vertex v: a tangent frame (origin v, normal = normalised sum of the unnormalised
// incident face normals), the square v ± R·X ± R·Y cut into grid x grid cells, of which those
// whose centre lies in the inscribed disk are used (208 for 16 x 16). Each cell's height is the
// signed distance t along the normal from the cell centre to the nearest candidate triangle
// crossed by the line through the centre (smallest |t| wins), or `no_hit_height`·R when none is.
// Heights are divided by R; moments z_pq = (p+1)/π · Σ conj(V_pq(ρ,θ)) · h · ΔA, ΔA = (2/grid)²,
// for 0 ≤ q ≤ p ≤ order, p−q even; the descriptor is their moduli (25 values at order 8),
// invariant to rotation about the normal, to rotation and translation of the mesh, and to scale.
//
// Candidate triangles are those with a vertex within Euclidean distance R of v (the reference
// code's rule) plus, with `include_large_faces`, faces longer than R whose closest point is within
// R (the reference rule misses big triangles, e.g. on CAD meshes, and reports "no surface" there).
//
// Vertices with no usable normal (no incident face, or only zero-area ones) take the normal of
// the nearby surface: the area-weighted normal of the candidate triangles. If that is zero too the
// descriptor is that of an empty neighbourhood (every cell at no_hit_height), never NaN.
//
// Sharing (`share_spacing` s > 0). The height map cannot tell apart two centres much closer than
// one of its cells, yet on a dense mesh a cell holds many vertices (about 6 at a million vertices
// and the default r): each one costs a full height map over the ~2 500 triangles within R. With
// sharing, samples are chosen in vertex index order: a vertex becomes a sample unless an earlier
// sample lies within s cells of it (Euclidean) with a normal whose cosine to its own is >= 0.95;
// vertices without a normal are always samples. Every other vertex takes the descriptor of its
// nearest such sample (ties: the lower index). Distances and angles only: the choice turns with
// the mesh. On a mesh whose vertices are farther apart than s cells nothing changes.
#pragma once

#include <meshsal/mesh.h>

#include <complex>
#include <functional>
#include <vector>

namespace meshsal {

enum class RadiusReading {
  Radius,  ///< the square is v ± r: r is half its side (the reference code; default)
  Side,    ///< the square has side r: v ± r/2 (the paper's wording "side length r")
};

struct DescribeOptions {
  double radius = 0.015;           ///< r as a fraction of mesh_scale() (paper: 3 × 0.5 %)
  double absolute_radius = 0.0;    ///< r in mesh units; overrides `radius` when > 0
  RadiusReading reading = RadiusReading::Radius;  ///< how r defines the square
  int grid = 16;                   ///< cells per side of the square (paper: 16)
  int order = 8;                   ///< highest Zernike order (paper: 8, giving 25 moduli)
  double no_hit_height = 1.5;      ///< height of a cell whose line meets no triangle, in units of R
  bool include_large_faces = true; ///< also use faces longer than R that pass within R
  /// Descriptor sharing on dense meshes, in grid cells (2R / grid): a vertex within this distance
  /// of a sample whose normal is within ~18° of its own takes that sample's descriptor (see
  /// below). 0 = every vertex its own descriptor (the paper).
  double share_spacing = 0.0;
};

/// Number of moments (and descriptor length) for an order: 25 for 8.
int zernike_count(int order);

/// The Zernike basis sampled on the grid's disk cells: for each used cell (row-major over the
/// grid, centre inside the unit disk) and each moment (p ascending, then q ascending),
/// conj(V_pq(ρ,θ)) · (p+1)/π · ΔA, so that moments = basis · heights.
struct ZernikeBasis {
  int grid = 0, order = 0;
  std::vector<int> cell_index;            ///< used cells: index = row * grid + column
  std::vector<double> cell_x, cell_y;     ///< their centres in [-1,1]²
  std::vector<int> p, q;                  ///< the moments' orders and repetitions
  std::vector<std::complex<double>> weight;  ///< n_moments × n_cells, row-major
  int n_cells() const { return (int)cell_index.size(); }
  int n_moments() const { return (int)p.size(); }
  /// Complex moments of per-cell heights (length n_cells).
  std::vector<std::complex<double>> moments(const std::vector<double>& heights) const;
};
ZernikeBasis zernike_basis(int grid, int order);

/// The radial polynomial R_p^q(ρ).
double zernike_radial(int p, int q, double rho);

/// Computes the descriptor of every vertex and stores it in `meshsal.zernike` (float[n]); records
/// the run in `meshsal.run.describe`. Returns the radius R used (mesh units). Deterministic for any
/// thread count. Throws OptionError on invalid options, InputError on a mesh without faces.
double describe(Mesh& mesh, const DescribeOptions& options = {});

/// describe() with a pause: `before_storing` is called on the calling thread once the descriptors
/// are computed and before the mesh is changed, so that a caller may let other threads read the
/// mesh until then (the all-in-one job builds the Ncut's graph and the fusion's geometric cues
/// beside describe). The same results; the logged seconds leave the pause out. What it throws
/// propagates, and nothing is stored.
double describe(Mesh& mesh, const DescribeOptions& options, const std::function<void()>& before_storing);

/// The same computation without touching the mesh's properties: row-major n_vertices × n. With
/// `only` (one flag per vertex), just the flagged vertices' rows are computed, each its own
/// descriptor (share_spacing is not applied: the values of share_spacing = 0); the others are 0.
/// `samples`, when given, receives the number of descriptors computed.
std::vector<float> zernike_descriptors(const Mesh& mesh, const DescribeOptions& options,
                                       double* radius_used = nullptr,
                                       const std::vector<unsigned char>* only = nullptr,
                                       std::size_t* samples = nullptr);

/// The flagged vertices' descriptors only, row-major (number flagged) × n, in ascending vertex
/// order: the same values as zernike_descriptors's rows with `only`, without the others' zero rows.
std::vector<float> zernike_descriptors_of(const Mesh& mesh, const DescribeOptions& options,
                                          const std::vector<unsigned char>& only);

}  // namespace meshsal
