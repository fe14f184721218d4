#include <meshsal/baselines.h>
#include <meshsal/describe.h>
#include <meshsal/error.h>
#include <meshsal/fusion.h>
#include <meshsal/geometry.h>
#include <meshsal/io.h>
#include <meshsal/log.h>
#include <meshsal/properties.h>
#include <meshsal/smooth.h>
#include <meshsal/validate.h>

#include "fastmath.h"
#include "given_normals.h"
#include "kernels.h"
#include "select.h"
#include "simd.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

namespace meshsal {

namespace {

void check_options(const FusionOptions& o) {
  for (double w : o.weights)
    if (!std::isfinite(w)) throw OptionError("fusion: every weight must be finite");
  if (!(o.coarse_radius > 0) || !std::isfinite(o.coarse_radius))
    throw OptionError("fusion: the coarse radius must be a positive number");
  if (!(o.coarse_share_spacing >= 0) || !std::isfinite(o.coarse_share_spacing))
    throw OptionError("fusion: the coarse share spacing must be a finite number >= 0 (grid cells)");
  if (!(o.protrusion_radius > 0) || !std::isfinite(o.protrusion_radius))
    throw OptionError("fusion: the protrusion radius must be a positive number");
  if (o.coarse_max_vertices < 1 || o.coarse_samples < 1)
    throw OptionError("fusion: the coarse descriptors need at least 1 vertex");
}

// z-scores `x` over the active vertices; inactive ones and a constant cue get 0
void zscore(std::vector<double>& x, const std::vector<char>& active) {
  double sum = 0, n = 0;
  for (std::size_t i = 0; i < x.size(); ++i)
    if (active[i]) sum += x[i], n += 1;
  const double mean = n > 0 ? sum / n : 0.0;
  double var = 0;
  for (std::size_t i = 0; i < x.size(); ++i)
    if (active[i]) var += (x[i] - mean) * (x[i] - mean);
  const double sd = n > 0 ? std::sqrt(var / n) : 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = active[i] && sd > 0 ? (x[i] - mean) / sd : 0.0;
}

// Per-vertex area: a third of each incident face's area.
std::vector<double> corner_areas(const Mesh& mesh) {
  std::vector<double> a(mesh.n_vertices(), 0.0);
  for (auto f : mesh.faces()) {
    const double fa = 0.5 * face_area_normal(mesh, f).norm() / 3.0;
    for (auto v : mesh.fv_range(f)) a[static_cast<std::size_t>(v.idx())] += fa;
  }
  return a;
}

// One tile of the contrast sums, d2 column-major nj × ni (column i: patch i's squared distances
// to the tile's nj patches j, contiguous): for each i, Σ_j a_j exp(−d2·inv_h) and Σ_j a_j sqrt(d2)
// into rd[i], rc[i], in 8 fixed lanes (j mod 8) added in lane order, so that every clone gives the
// same bits; when cd is not null, also for each j the sums over i (weights ai) into cd[j], cc[j],
// i in order. Each entry's exp and sqrt serve both sums: the distances are symmetric, so a tile
// off the diagonal counts for both of its blocks. e and q: scratch of nj doubles.
MESHSAL_AVX2_CLONES
void contrast_tile(std::ptrdiff_t ni, std::ptrdiff_t nj, const double* __restrict d2, const double* __restrict ai,
                   const double* __restrict aj, double inv_h, double* __restrict rd, double* __restrict rc,
                   double* __restrict cd, double* __restrict cc, double* __restrict e, double* __restrict q) {
  const bool cols = cd != nullptr;
  if (cols)
    for (std::ptrdiff_t j = 0; j < nj; ++j) cd[j] = 0, cc[j] = 0;
  for (std::ptrdiff_t i = 0; i < ni; ++i) {
    const double* col = d2 + i * nj;
    for (std::ptrdiff_t j = 0; j < nj; ++j) e[j] = detail::exp_nonpositive(-col[j] * inv_h), q[j] = std::sqrt(col[j]);
    double dens[8] = {0, 0, 0, 0, 0, 0, 0, 0}, con[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    std::ptrdiff_t j = 0;
    for (; j + 8 <= nj; j += 8)
      for (int l = 0; l < 8; ++l) dens[l] += aj[j + l] * e[j + l], con[l] += aj[j + l] * q[j + l];
    for (int l = 0; j < nj; ++j, ++l) dens[l] += aj[j] * e[j], con[l] += aj[j] * q[j];
    double ds = 0, cs = 0;
    for (int l = 0; l < 8; ++l) ds += dens[l], cs += con[l];
    rd[i] = ds, rc[i] = cs;
    if (cols) {
      const double w = ai[i];
      for (std::ptrdiff_t k = 0; k < nj; ++k) cd[k] += w * e[k], cc[k] += w * q[k];
    }
  }
}

// The patch-level cues of one descriptor field (row-major n × d, per mesh vertex): per vertex the
// distance to the mean descriptor, and per patch the rarity, global and local contrast.
struct ScaleCues {
  std::vector<double> distance, rarity, global, local;  // distance per vertex, the rest per patch
};

// A descriptor field over the mesh's vertices, row-major: vertex i's descriptor is row row_of[i]
// of `rows` (d floats), or row i when row_of is empty. The coarse descriptors are computed at a
// few thousand vertices and shared along the edges, so their field holds those rows only.
struct Field {
  std::vector<float> rows;
  std::vector<std::size_t> row_of;
  std::vector<const float*> row_ptr;  // or vertex i's descriptor elsewhere (the mesh's property)
  std::size_t d = 0;
  const float* row(std::size_t i) const {
    if (!row_ptr.empty()) return row_ptr[i];
    return rows.data() + (row_of.empty() ? i : row_of[i]) * d;
  }
};

ScaleCues scale_cues(const Field& f, const std::vector<int>& patch, int n_patches,
                     const std::vector<double>& area, const std::vector<char>& active,
                     const std::vector<std::vector<int>>& ring2) {
  const std::size_t nv = patch.size(), np = static_cast<std::size_t>(n_patches), d = f.d;
  ScaleCues c;
  std::vector<double> mean(d, 0.0);
  double cnt = 0;
  for (std::size_t i = 0; i < nv; ++i)
    if (active[i]) {
      const float* z = f.row(i);
      for (std::size_t k = 0; k < d; ++k) mean[k] += z[k];
      cnt += 1;
    }
  for (double& m : mean) m /= std::max(cnt, 1.0);
  c.distance.assign(nv, 0.0);
  for (std::size_t i = 0; i < nv; ++i) {
    const float* z = f.row(i);
    double s = 0;
    for (std::size_t k = 0; k < d; ++k) s += (z[k] - mean[k]) * (z[k] - mean[k]);
    c.distance[i] = std::sqrt(s);
  }
  // patch means (over the patch's vertices in a face) and areas
  Eigen::MatrixXd Z = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(np), static_cast<Eigen::Index>(d));
  std::vector<double> count(np, 0.0), pa(np, 0.0);
  for (std::size_t i = 0; i < nv; ++i) {
    if (!active[i] || patch[i] < 0) continue;
    const auto p = static_cast<Eigen::Index>(patch[i]);
    const float* z = f.row(i);
    for (std::size_t k = 0; k < d; ++k) Z(p, static_cast<Eigen::Index>(k)) += z[k];
    count[static_cast<std::size_t>(p)] += 1;
    pa[static_cast<std::size_t>(p)] += area[i];
  }
  for (std::size_t p = 0; p < np; ++p)
    if (count[p] > 0) Z.row(static_cast<Eigen::Index>(p)) /= count[p];
  double total = 0;
  for (double a : pa) total += a;
  if (!(total > 0)) total = 1;
  // squared distances between patch means, as matrix products of fixed blocks (so every entry's
  // sum is the same for any thread count); h is the median over the pairs (i, j > i) of every
  // k-th row i (all rows up to 1 000 patches), from products of kBlock sampled rows with all rows
  const Eigen::VectorXd sq = Z.rowwise().squaredNorm();
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(np);
  constexpr std::ptrdiff_t kBlock = 64;
  // out (nj × ni, column-major): the squared distances of patches j0 .. j0 + nj − 1 (rows) to
  // patches i0, i0 + step, … (ni columns), from the products of Z's rows
  auto squared_distances = [&](std::ptrdiff_t j0, std::ptrdiff_t nj, std::ptrdiff_t i0, std::ptrdiff_t step,
                               std::ptrdiff_t ni, Eigen::MatrixXd& out) {
    out.resize(nj, ni);
    detail::product_abt(Z.data() + j0, n, nj, Z.data() + i0, step, n, ni, Z.cols(), out.data());
    for (std::ptrdiff_t r = 0; r < ni; ++r) {
      const double si = sq[i0 + r * step];
      double* col = out.col(r).data();
      for (std::ptrdiff_t k = 0; k < nj; ++k) col[k] = std::max(0.0, si + sq[j0 + k] - 2.0 * col[k]);
    }
  };
  const std::ptrdiff_t stride = std::max<std::ptrdiff_t>(1, (n + 999) / 1000);
  const std::ptrdiff_t n_rows = (n + stride - 1) / stride;  // rows r · stride
  const std::ptrdiff_t n_blocks = (n_rows + kBlock - 1) / kBlock;
  // The median by the order keys' top 16 bits (select.h) without storing the pairs (at 3 000 patches
  // they are 3 M doubles, whose zeroing and page faults cost more than computing them twice): one
  // pass counts every pair's bin, a second keeps the pairs in the median's bin, and kth_smallest
  // finishes on those. The same value as kth_smallest over every pair.
  const auto for_each_pair_block = [&](auto&& visit) {
#pragma omp parallel
    {
      Eigen::MatrixXd d2;
      auto state = visit.begin_thread();
#pragma omp for schedule(static)
      for (std::ptrdiff_t b = 0; b < n_blocks; ++b) {
        const std::ptrdiff_t r0 = b * kBlock, nb_rows = std::min(kBlock, n_rows - r0);
        squared_distances(0, n, r0 * stride, stride, nb_rows, d2);
        for (std::ptrdiff_t r = 0; r < nb_rows; ++r) {
          const std::ptrdiff_t i = (r0 + r) * stride;
          visit.pairs(state, d2.col(r).data() + i + 1, n - i - 1);
        }
      }
#pragma omp critical(fusion_median)
      visit.end_thread(state);
    }
  };
  std::size_t n_pairs = 0;
  std::vector<std::size_t> bins(std::size_t(1) << 16, 0);
  struct Count {
    std::vector<std::size_t>& bins;
    std::size_t& total;
    std::vector<std::size_t> begin_thread() const { return std::vector<std::size_t>(bins.size(), 0); }
    void pairs(std::vector<std::size_t>& c, const double* x, std::ptrdiff_t m) const {
      for (std::ptrdiff_t k = 0; k < m; ++k) ++c[detail::top_bin(x[k])];
    }
    void end_thread(std::vector<std::size_t>& c) const {
      for (std::size_t k = 0; k < c.size(); ++k) bins[k] += c[k], total += c[k];
    }
  };
  for_each_pair_block(Count{bins, n_pairs});
  double h = 1.0;
  if (n_pairs > 0) {
    std::size_t rank = n_pairs / 2;
    const std::uint32_t top = detail::bin_of_rank(bins, rank);
    std::vector<double> kept;
    kept.reserve(bins[top]);
    struct Keep {
      std::vector<double>& kept;
      std::uint32_t top;
      std::vector<double> begin_thread() const { return {}; }
      void pairs(std::vector<double>& v, const double* x, std::ptrdiff_t m) const {
        for (std::ptrdiff_t k = 0; k < m; ++k)
          if (detail::top_bin(x[k]) == top) v.push_back(x[k]);
      }
      void end_thread(std::vector<double>& v) const { kept.insert(kept.end(), v.begin(), v.end()); }
    };
    for_each_pair_block(Keep{kept, top});
    const double mid = detail::kth_smallest(kept, rank);  // the order of `kept` does not matter
    h = mid > 0 ? mid : 1.0;
  }
  c.rarity.assign(np, 0.0), c.global.assign(np, 0.0), c.local.assign(np, 0.0);
  // the contrast sums by tiles of kTile × kTile patch pairs, each tile I <= J once (the distances
  // are symmetric): tile (I, J) gives block I's partial sums over block J and, off the diagonal,
  // block J's over block I. part[(I·nb + J)·kTile + r] holds block I's row r's sums over block J;
  // each row adds its nb partial sums in block order, so the bits are the same for any thread count
  // (128 rows a tile up to 8 192 patches; beyond, at most 64 blocks, so that the partial sums
  // take 64² · kTile · 16 bytes, ~1 KB a patch)
  const std::ptrdiff_t kTile = std::max<std::ptrdiff_t>(128, ((n + 63) / 64 + 7) / 8 * 8);
  const std::ptrdiff_t nb = (n + kTile - 1) / kTile;
  std::vector<double> part_d(static_cast<std::size_t>(nb * nb * kTile), 0.0), part_c(part_d.size(), 0.0);
  std::vector<std::pair<std::ptrdiff_t, std::ptrdiff_t>> tiles;
  for (std::ptrdiff_t I = 0; I < nb; ++I)
    for (std::ptrdiff_t J = I; J < nb; ++J) tiles.emplace_back(I, J);
  const std::ptrdiff_t n_tiles = static_cast<std::ptrdiff_t>(tiles.size());
  const double inv_h = 1.0 / h;
#pragma omp parallel
  {
    Eigen::MatrixXd d2;
    std::vector<double> e(static_cast<std::size_t>(kTile)), q(static_cast<std::size_t>(kTile));
#pragma omp for schedule(dynamic, 4)
    for (std::ptrdiff_t t = 0; t < n_tiles; ++t) {
      const std::ptrdiff_t I = tiles[static_cast<std::size_t>(t)].first, J = tiles[static_cast<std::size_t>(t)].second;
      const std::ptrdiff_t i0 = I * kTile, ni = std::min(kTile, n - i0), j0 = J * kTile, nj = std::min(kTile, n - j0);
      squared_distances(j0, nj, i0, 1, ni, d2);  // column r: patch i0 + r
      const auto at = [&](std::ptrdiff_t a, std::ptrdiff_t b) { return static_cast<std::size_t>((a * nb + b) * kTile); };
      contrast_tile(ni, nj, d2.data(), pa.data() + i0, pa.data() + j0, inv_h, &part_d[at(I, J)], &part_c[at(I, J)],
                    I != J ? &part_d[at(J, I)] : nullptr, I != J ? &part_c[at(J, I)] : nullptr, e.data(), q.data());
    }
  }
#pragma omp parallel
  {
    Eigen::VectorXd m(static_cast<Eigen::Index>(d));
#pragma omp for schedule(static)
    for (std::ptrdiff_t i = 0; i < n; ++i) {
      const std::ptrdiff_t I = i / kTile, r = i % kTile;
      double dens = 0, con = 0;
      for (std::ptrdiff_t J = 0; J < nb; ++J) {
        dens += part_d[static_cast<std::size_t>((I * nb + J) * kTile + r)];
        con += part_c[static_cast<std::size_t>((I * nb + J) * kTile + r)];
      }
      c.rarity[static_cast<std::size_t>(i)] = -std::log(dens / total + 1e-300);
      c.global[static_cast<std::size_t>(i)] = con / total;
      const auto& nb2 = ring2[static_cast<std::size_t>(i)];
      if (!nb2.empty()) {
        m.setZero();
        for (int j : nb2) m += Z.row(j).transpose();
        m /= static_cast<double>(nb2.size());
        c.local[static_cast<std::size_t>(i)] = (Z.row(i).transpose() - m).norm();
      }
    }
  }
  return c;
}

// Patches within two rings of each patch (patches sharing a mesh edge are one ring apart), itself
// excluded, sorted.
std::vector<std::vector<int>> patch_rings(const Mesh& mesh, const std::vector<int>& patch, int n_patches,
                                          std::vector<std::vector<int>>& ring1) {
  std::vector<std::vector<int>> adj(static_cast<std::size_t>(n_patches));
  for (auto e : mesh.edges()) {
    const auto h = mesh.halfedge_handle(e, 0);
    const int a = patch[static_cast<std::size_t>(mesh.from_vertex_handle(h).idx())];
    const int b = patch[static_cast<std::size_t>(mesh.to_vertex_handle(h).idx())];
    if (a >= 0 && b >= 0 && a != b) adj[static_cast<std::size_t>(a)].push_back(b), adj[static_cast<std::size_t>(b)].push_back(a);
  }
  for (auto& a : adj) {
    std::sort(a.begin(), a.end());
    a.erase(std::unique(a.begin(), a.end()), a.end());
  }
  std::vector<std::vector<int>> ring2(adj.size());
  for (std::size_t p = 0; p < adj.size(); ++p) {
    auto& r = ring2[p];
    for (int q : adj[p]) {
      r.push_back(q);
      for (int s : adj[static_cast<std::size_t>(q)]) r.push_back(s);
    }
    std::sort(r.begin(), r.end());
    r.erase(std::unique(r.begin(), r.end()), r.end());
    r.erase(std::remove(r.begin(), r.end(), static_cast<int>(p)), r.end());
  }
  ring1 = std::move(adj);
  return ring2;
}

// For each vertex the sample nearest to it along the edges (BFS from all samples at once, in
// index order: the nearest by hops, ties to the lower index), −1 where no sample is reachable.
std::vector<int> nearest_sample(const Mesh& mesh, const std::vector<unsigned char>& sample) {
  const std::size_t nv = mesh.n_vertices();
  std::vector<int> start, ring;  // the one-rings in circulation order (vv_range's)
  vertex_rings(mesh, start, ring);
  std::vector<int> from(nv, -1), queue;  // first in, first out: queue[head..]
  queue.reserve(nv);
  for (std::size_t i = 0; i < nv; ++i)
    if (sample[i]) from[i] = static_cast<int>(i), queue.push_back(static_cast<int>(i));
  for (std::size_t head = 0; head < queue.size(); ++head) {
    const int v = queue[head];
    for (int k = start[v]; k < start[v + 1]; ++k) {
      const auto u = static_cast<std::size_t>(ring[static_cast<std::size_t>(k)]);
      if (from[u] < 0) from[u] = from[static_cast<std::size_t>(v)], queue.push_back(static_cast<int>(u));
    }
  }
  return from;
}

// Coarse descriptors at every vertex, or at every k-th vertex and shared along the edges (BFS
// from all samples at once, in index order: the nearest sample by hops, ties to the lower index).
// The field keeps the computed rows only, and a zero row for the vertices that get none.
// `owner` (when not null) gets the vertex whose descriptor each row is (−1 for the zero row), or
// stays empty when every vertex has its own row.
Field coarse_descriptors(const Mesh& mesh, const FusionOptions& o, const std::vector<Vec3>& normals,
                         std::size_t* samples, std::vector<int>* owner = nullptr) {
  DescribeOptions d;
  d.radius = o.coarse_radius;
  const std::size_t nv = mesh.n_vertices();
  Field f;
  f.d = static_cast<std::size_t>(zernike_count(d.order));
  if (nv <= o.coarse_max_vertices) {
    d.share_spacing = o.coarse_share_spacing;
    f.rows = detail::zernike_descriptors(mesh, d, samples, normals);
    return f;
  }
  const std::size_t stride = (nv + o.coarse_samples - 1) / o.coarse_samples;
  std::vector<unsigned char> only(nv, 0);
  for (std::size_t i = 0; i < nv; i += stride) only[i] = 1;
  std::vector<float> z = detail::zernike_descriptors_of(mesh, d, only, normals);
  const std::vector<int> from = nearest_sample(mesh, only);
  *samples = 0;
  for (unsigned char flag : only) *samples += flag;
  // rows: the samples' (vertex i = r·stride is row r, zernike_descriptors_of's order), then the
  // vertices of a face in a component without a sample (they get their own descriptor), then 0
  f.row_of.assign(nv, 0);
  const std::vector<char> active = in_face(mesh);
  std::vector<unsigned char> rest(nv, 0);
  std::size_t n_rest = 0;
  for (std::size_t i = 0; i < nv; ++i)
    if (from[i] < 0 && active[i]) rest[i] = 1, ++n_rest;
  if (n_rest > 0) {
    const std::vector<float> zr = detail::zernike_descriptors_of(mesh, d, rest, normals);
    z.insert(z.end(), zr.begin(), zr.end());
  }
  const std::size_t zero_row = *samples + n_rest;
  z.resize((zero_row + 1) * f.d, 0.0f);
  std::size_t next_rest = *samples;
  for (std::size_t i = 0; i < nv; ++i)
    f.row_of[i] = from[i] >= 0 ? static_cast<std::size_t>(from[i]) / stride : (rest[i] ? next_rest++ : zero_row);
  *samples += n_rest;
  f.rows = std::move(z);
  if (owner) {
    owner->assign(zero_row + 1, -1);
    for (std::size_t i = 0; i < nv; ++i)
      if (f.row_of[i] != zero_row && (from[i] == static_cast<int>(i) || rest[i])) (*owner)[f.row_of[i]] = static_cast<int>(i);
  }
  return f;
}

}  // namespace

double orientation_sign(const Mesh& mesh) {
  constexpr double kEnclosing = 0.01;  // a sphere: volume / (area · scale) = 1/6 (scale 2R)
  const std::vector<char> active = in_face(mesh);
  Vec3 c(0, 0, 0);
  double n = 0;
  for (std::size_t i = 0; i < active.size(); ++i)
    if (active[i]) c += mesh.point(Mesh::VertexHandle(static_cast<int>(i))), n += 1;
  if (n == 0) return 1.0;
  c /= n;
  double volume = 0, area = 0;  // six times the signed volume about c, twice the area; face order
  for (auto f : mesh.faces()) {
    auto fv = mesh.cfv_iter(f);
    const Vec3 p0 = mesh.point(*fv) - c;
    const Vec3 p1 = mesh.point(*++fv) - c;
    const Vec3 p2 = mesh.point(*++fv) - c;
    volume += OpenMesh::dot(p0, OpenMesh::cross(p1, p2));
    area += OpenMesh::cross(p1 - p0, p2 - p0).norm();
  }
  // an open sheet encloses next to nothing: its winding is taken as it is
  return volume < -kEnclosing * area * mesh_scale(mesh) ? -1.0 : 1.0;
}

namespace {

// What every protrusion radius shares.
struct SurfaceSamples {
  std::vector<char> active;
  std::vector<Vec3> normal;
  std::vector<double> area;
  double sign = 1.0;
};

// The protrusion's sums over one run [k, end) of the sorted points (structure of arrays: points
// px, py, pz, normals nx, ny, nz, areas ar): for each point j with |p_j − p|² <= r2 and
// n_j · nrm > 0, in run order, sum += a_j and m += a_j (p_j − p). Four points are tested at a time
// and the failing ones add an exact +0.0 (their terms masked to zero bits); the adds stay one
// after another in run order, each product and sum the scalar one (|d|² = (dx² + dy²) + dz², as
// OpenMesh's sqrnorm; no fused multiply-add in either clone), so the bits are the scalar loop's.
struct PackedPoints {
  std::vector<double> px, py, pz, nx, ny, nz, ar;
};

MESHSAL_AVX2_CLONES
void protrusion_run(const PackedPoints& q, std::size_t k, std::size_t end, const double* p, const double* nrm,
                    double r2, double* sum /* a, m0, m1, m2 */) {
  using detail::Double4;
  double a = sum[0], m0 = sum[1], m1 = sum[2], m2 = sum[3];
  const Double4 p0 = {p[0], p[0], p[0], p[0]}, p1 = {p[1], p[1], p[1], p[1]}, p2 = {p[2], p[2], p[2], p[2]};
  const Double4 n0 = {nrm[0], nrm[0], nrm[0], nrm[0]}, n1 = {nrm[1], nrm[1], nrm[1], nrm[1]},
                n2 = {nrm[2], nrm[2], nrm[2], nrm[2]}, rr = {r2, r2, r2, r2}, zero = {0, 0, 0, 0};
  for (; k + 4 <= end; k += 4) {
    Double4 x, y, z, u, v, s, w;  // loaded with memcpy (never a Double4 by value through a call)
    std::memcpy(&x, q.px.data() + k, sizeof x), std::memcpy(&y, q.py.data() + k, sizeof y),
        std::memcpy(&z, q.pz.data() + k, sizeof z), std::memcpy(&u, q.nx.data() + k, sizeof u),
        std::memcpy(&v, q.ny.data() + k, sizeof v), std::memcpy(&s, q.nz.data() + k, sizeof s),
        std::memcpy(&w, q.ar.data() + k, sizeof w);
    const Double4 dx = x - p0, dy = y - p1, dz = z - p2;
    const Double4 d2 = (dx * dx + dy * dy) + dz * dz;
    const Double4 t = (u * n0 + v * n1) + s * n2;
    typedef long Mask __attribute__((vector_size(32)));  // what comparing two Double4 gives
    const Mask pass = ~((d2 > rr) | (t <= zero));  // !(d² > r²) && !(n·n_j <= 0), as the scalar test
    // (a vector cast reinterprets the bits): the failing lanes' terms become +0.0
    const Double4 wa = (Double4)((Mask)w & pass), wx = (Double4)((Mask)(w * dx) & pass),
                  wy = (Double4)((Mask)(w * dy) & pass), wz = (Double4)((Mask)(w * dz) & pass);
    for (int l = 0; l < 4; ++l) a += wa[l], m0 += wx[l], m1 += wy[l], m2 += wz[l];
  }
  for (; k < end; ++k) {
    const double dx = q.px[k] - p[0], dy = q.py[k] - p[1], dz = q.pz[k] - p[2];
    if ((dx * dx + dy * dy) + dz * dz > r2 || (q.nx[k] * nrm[0] + q.ny[k] * nrm[1]) + q.nz[k] * nrm[2] <= 0) continue;
    const double w = q.ar[k];
    a += w, m0 += w * dx, m1 += w * dy, m2 += w * dz;
  }
  sum[0] = a, sum[1] = m0, sum[2] = m1, sum[3] = m2;
}

SurfaceSamples surface_samples(const Mesh& mesh) {
  return {in_face(mesh), vertex_normals(mesh), corner_areas(mesh), orientation_sign(mesh)};
}

std::vector<double> protrusion_of(const Mesh& mesh, const SurfaceSamples& g, double radius,
                                  const std::vector<unsigned char>* only, std::size_t max_points) {
  if (!(radius > 0) || !std::isfinite(radius)) throw OptionError("protrusion: the radius must be a positive number");
  const std::size_t nv = mesh.n_vertices();
  if (only && only->size() != nv) throw InputError("protrusion: the vertex mask has another length than the mesh");
  std::vector<double> out(nv, 0.0);
  const std::vector<char>& active = g.active;
  const std::vector<Vec3>& normal = g.normal;
  const std::vector<double>& area = g.area;
  // the points: every k-th vertex in a face (with area), in index order
  std::size_t n_active = 0;
  for (std::size_t i = 0; i < nv; ++i) n_active += active[i] && area[i] > 0;
  if (n_active == 0) return out;
  const std::size_t stride = max_points > 0 && n_active > max_points ? (n_active + max_points - 1) / max_points : 1;
  std::vector<int> pts;
  pts.reserve(n_active / stride + 1);
  for (std::size_t i = 0, seen = 0; i < nv; ++i)
    if (active[i] && area[i] > 0 && seen++ % stride == 0) pts.push_back(static_cast<int>(i));
  // a grid of cells of side h >= radius, so that the ball around any vertex lies in the 27 cells
  // around its own; the points sorted by cell, then by index
  Vec3 lo(std::numeric_limits<double>::max()), hi(-std::numeric_limits<double>::max());
  for (std::size_t i = 0; i < nv; ++i)  // over every vertex asked about, not just the points
    if (active[i]) lo.minimize(mesh.point(Mesh::VertexHandle(static_cast<int>(i)))), hi.maximize(mesh.point(Mesh::VertexHandle(static_cast<int>(i))));
  constexpr std::int64_t kCells = std::int64_t(1) << 20;
  const double extent = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
  const double h = std::max(radius, extent / double(kCells - 2));
  auto cell = [&](const Vec3& p, int axis) {
    return static_cast<std::int64_t>(std::floor((p[axis] - lo[axis]) / h));
  };
  auto key = [&](std::int64_t x, std::int64_t y, std::int64_t z) { return (x * kCells + y) * kCells + z; };
  std::vector<std::int64_t> keys(pts.size());
  PackedPoints q;  // the points' data in the sorted order
  {
    std::vector<std::pair<std::int64_t, int>> sorted(pts.size());
    for (std::size_t k = 0; k < pts.size(); ++k) {
      const Vec3& p = mesh.point(Mesh::VertexHandle(pts[k]));
      sorted[k] = {key(cell(p, 0), cell(p, 1), cell(p, 2)), pts[k]};
    }
    std::sort(sorted.begin(), sorted.end());
    for (std::vector<double>* v : {&q.px, &q.py, &q.pz, &q.nx, &q.ny, &q.nz, &q.ar}) v->resize(sorted.size());
    for (std::size_t k = 0; k < sorted.size(); ++k) {
      keys[k] = sorted[k].first;
      const auto j = static_cast<std::size_t>(sorted[k].second);
      const Vec3& pj = mesh.point(Mesh::VertexHandle(sorted[k].second));
      q.px[k] = pj[0], q.py[k] = pj[1], q.pz[k] = pj[2];
      q.nx[k] = normal[j][0], q.ny[k] = normal[j][1], q.nz[k] = normal[j][2], q.ar[k] = area[j];
    }
  }
  const double r2 = radius * radius, sign = g.sign;
  // with a point stride, and every vertex asked: the value at the points only, each other vertex
  // taking its nearest point's along the edges (a few edges away, against a radius of many)
  std::vector<unsigned char> at;
  std::vector<int> from;
  if (!only && stride > 1) {
    at.assign(nv, 0);
    for (int i : pts) at[static_cast<std::size_t>(i)] = 1;
    from = nearest_sample(mesh, at);
    for (std::size_t i = 0; i < nv; ++i)  // a component without a point: its own values
      if (active[i] && from[i] < 0) at[i] = 1;
    only = &at;
  }
  const auto n = static_cast<std::ptrdiff_t>(nv);
#pragma omp parallel for schedule(dynamic, 512)
  for (std::ptrdiff_t vi = 0; vi < n; ++vi) {  // each vertex its own entry; sums in a fixed order
    const auto i = static_cast<std::size_t>(vi);
    if (!active[i] || (only && !(*only)[i]) || normal[i].sqrnorm() == 0) continue;
    const Vec3& p = mesh.point(Mesh::VertexHandle(static_cast<int>(i)));
    const Vec3& nrm = normal[i];
    const std::int64_t cx = cell(p, 0), cy = cell(p, 1), cz = cell(p, 2);
    double sum[4] = {0, 0, 0, 0};  // Σ a_j, then Σ a_j (p_j − p)
    for (std::int64_t x = cx - 1; x <= cx + 1; ++x)
      for (std::int64_t y = cy - 1; y <= cy + 1; ++y) {
        if (x < 0 || y < 0 || x >= kCells || y >= kCells) continue;
        const std::int64_t z0 = std::max<std::int64_t>(cz - 1, 0), z1 = std::min<std::int64_t>(cz + 1, kCells - 1);
        if (z0 > z1) continue;
        // the three cells (x, y, z0..z1) are contiguous in key order
        const auto b = std::lower_bound(keys.begin(), keys.end(), key(x, y, z0));
        const auto e = std::upper_bound(b, keys.end(), key(x, y, z1));
        protrusion_run(q, static_cast<std::size_t>(b - keys.begin()), static_cast<std::size_t>(e - keys.begin()),
                       p.data(), nrm.data(), r2, sum);
      }
    const double a = sum[0];
    if (a > 0) out[i] = -sign * OpenMesh::dot(nrm, Vec3(sum[1], sum[2], sum[3])) / (a * radius);
  }
  if (!from.empty())
    for (std::size_t i = 0; i < nv; ++i)
      if (active[i] && from[i] >= 0 && from[i] != static_cast<int>(i)) out[i] = out[static_cast<std::size_t>(from[i])];
  return out;
}

}  // namespace

std::vector<double> protrusion(const Mesh& mesh, double radius, const std::vector<unsigned char>* only,
                               std::size_t max_points) {
  if (!(radius > 0) || !std::isfinite(radius)) throw OptionError("protrusion: the radius must be a positive number");
  return protrusion_of(mesh, surface_samples(mesh), radius, only, max_points);
}

const std::array<const char*, kFusionCues>& fusion_cue_names() {
  static const std::array<const char*, kFusionCues> names{
      "curvature",         "log_curvature",     "chain",             "foreground",
      "distance",          "rarity",            "global_contrast",   "local_contrast",
      "coarse_distance",   "coarse_rarity",     "coarse_global_contrast", "coarse_local_contrast",
      "spread_curvature",  "protrusion",        "coarse_protrusion"};
  return names;
}

int fusion_cue_index(const std::string& name) {
  const auto& names = fusion_cue_names();
  const auto it = std::find_if(names.begin(), names.end(), [&](const char* c) { return name == c; });
  return it == names.end() ? -1 : static_cast<int>(it - names.begin());
}

std::array<double, kFusionCues> default_fusion_weights() {
  // `meshsal-eval --dataset ../shared/data/gaze --train-fusion weights.txt --train-without
  // spread_curvature --cue-ridge protrusion=70,coarse_protrusion=70 --choose-cue-ridge
  // 14,42,70,100,140,200,400 --featurepoints ../shared/data/featurepoints --meshes
  // ../shared/data/meshes` (ridge 1, the default; docs/evaluation.md), 2026-12-18. spread_curvature
  // stays at 0, and the protrusions' further ridge is the one the protocol chooses (42): the
  // largest held-out gaze LCC among the ridges whose held-out feature-point percentile is within
  // 0.05 of the best (Lee 2005's); fitted freely, the protrusions lower the feature points' below that.
  return {0.0573796, 0.0533021, -0.0561601, -0.0178443,
          0.0275605, -0.0348114, -0.0360149, -0.0696705,
          0.0286217, 0.00244374, 0.0270162, 0.121448,
          0, 0.0374281, 0.0334961};
}

std::array<double, kFusionCues> gaze_fusion_weights() {
  // The same command without --cue-ridge (docs/evaluation.md), 2026-12-18.
  return {0.0503196, 0.0317036, -0.0487879, -0.018598,
          0.0121199, -0.00849337, -0.0378248, -0.0694034,
          0.00760874, -0.00366636, 0.00653857, 0.106046,
          0, 0.126837, 0.0947041};
}

double curvature_spread(const std::vector<double>& abs_h, const std::vector<double>& area,
                        const std::vector<char>& active) {
  if (area.size() != abs_h.size() || active.size() != abs_h.size())
    throw InputError("curvature_spread: |H|, areas and the active flags differ in length");
  constexpr double kSpreadKurtosis = 10.0;
  double w = 0, m1 = 0;
  for (std::size_t i = 0; i < abs_h.size(); ++i)
    if (active[i]) w += area[i], m1 += area[i] * abs_h[i];
  if (!(w > 0)) return 0.0;
  m1 /= w;
  double m2 = 0, m4 = 0;
  for (std::size_t i = 0; i < abs_h.size(); ++i)
    if (active[i]) {
      const double d2 = (abs_h[i] - m1) * (abs_h[i] - m1);
      m2 += area[i] * d2, m4 += area[i] * d2 * d2;
    }
  m2 /= w, m4 /= w;
  if (!(m2 > 1e-24 * m1 * m1) || !std::isfinite(m4)) return 0.0;  // constant, up to rounding
  const double kurtosis = m4 / (m2 * m2);
  return 1.0 / (1.0 + (kurtosis / kSpreadKurtosis) * (kurtosis / kSpreadKurtosis));
}

namespace {

// The patch-level cues (foreground and the six contrasts) are smoothed; the others are not.
constexpr std::array<bool, kFusionCues> kPatchCue{false, false, false, true,  false, true,  true,  true,
                                                  false, true,  true,  true,  false, false, false};
constexpr int kPatchSteps = 3;  // averaging steps over the patch graph

// What the cues are made of (column() makes one at a time, z-scored, the patch cues not yet
// smoothed: thirteen columns of n_vertices doubles would be 224 MB at 2 M vertices), and what
// the patch cues' smoothing needs.
// The cues' parts that read only the geometry (FusionGeometry): no stage's property.
struct GeometryCues {
  std::size_t n_vertices = 0, n_faces = 0;
  FusionOptions options;                 // the radii and sample counts they were made with
  std::vector<char> active;
  std::vector<double> area;              // corner areas
  Field coarse;                          // the coarse descriptors (rows of its samples)
  std::size_t coarse_samples = 0;
  std::vector<double> protrusion, coarse_protrusion;  // per vertex
  std::vector<double> abs_h;             // |H| per vertex
  double eps = 0;                        // 10⁻³ median |H| (log_curvature's offset)
  double spread = 0;                     // curvature_spread()
};

GeometryCues geometry_cues(const Mesh& mesh, const FusionOptions& o) {
  check_options(o);
  GeometryCues gc;
  gc.n_vertices = mesh.n_vertices(), gc.n_faces = mesh.n_faces();
  gc.options = o;
  const std::size_t nv = mesh.n_vertices();
  gc.active = in_face(mesh);
  const std::vector<char>& active = gc.active;
  gc.area = corner_areas(mesh);
  const std::vector<Vec3> normals = vertex_normals(mesh);  // once, for the coarse descriptors, the protrusions and |H|
  std::vector<int> owner;  // the vertex of each coarse row, when they are shared
  gc.coarse = coarse_descriptors(mesh, o, normals, &gc.coarse_samples, &owner);
  const double scale = mesh_scale(mesh);
  const SurfaceSamples g{active, normals, gc.area, orientation_sign(mesh)};
  constexpr std::size_t kPoints = 100000;  // protrusion()'s default
  gc.protrusion = protrusion_of(mesh, g, o.protrusion_radius * scale, nullptr, kPoints);
  if (owner.empty()) {
    gc.coarse_protrusion = protrusion_of(mesh, g, o.coarse_radius * scale, nullptr, kPoints);
  } else {  // at the coarse descriptors' vertices, shared as their descriptors are
    std::vector<unsigned char> at(nv, 0);
    for (int v : owner)
      if (v >= 0) at[static_cast<std::size_t>(v)] = 1;
    const std::vector<double> p = protrusion_of(mesh, g, o.coarse_radius * scale, &at, kPoints);
    gc.coarse_protrusion.assign(nv, 0.0);
    for (std::size_t i = 0; i < nv; ++i) {
      const int v = owner[gc.coarse.row_of[i]];
      gc.coarse_protrusion[i] = v >= 0 ? p[static_cast<std::size_t>(v)] : 0.0;
    }
  }
  const std::vector<double> H = detail::mean_curvature(mesh, normals);
  std::vector<double>& absH = gc.abs_h;
  absH.resize(nv);
  for (std::size_t i = 0; i < nv; ++i) absH[i] = std::abs(H[i]);
  std::vector<double> sorted;
  for (std::size_t i = 0; i < nv; ++i)
    if (active[i]) sorted.push_back(absH[i]);
  double median = 0;
  if (!sorted.empty()) median = detail::kth_smallest(sorted, sorted.size() / 2);
  gc.eps = median > 0 ? 1e-3 * median : 1e-300;
  gc.spread = curvature_spread(absH, gc.area, active);
  return gc;
}

// Whether geometry cues made with `made` serve a fusion with `o` (all but the weights equal).
bool same_geometry_options(const FusionOptions& made, const FusionOptions& o) {
  return made.coarse_radius == o.coarse_radius && made.protrusion_radius == o.protrusion_radius &&
         made.coarse_max_vertices == o.coarse_max_vertices && made.coarse_samples == o.coarse_samples &&
         made.coarse_share_spacing == o.coarse_share_spacing;
}

struct RawCues {
  std::unique_ptr<const GeometryCues> own;  // when made here
  const GeometryCues* geo = nullptr;        // own, or the caller's
  std::vector<float> chain, foreground;  // the chain's smoothed map and S_f, per vertex
  ScaleCues fine, coarse;
  std::vector<int> patch;
  std::vector<std::vector<int>> ring1;   // patch graph
  int vertex_steps = 1;                  // the smooth stage's explicit rule at spread 1
  bool again = false;                    // an earlier fusion kept the chain's map aside
};

// The cues of the mesh's stages' properties, with the geometric ones given (`pre`, checked
// against the mesh and the options) or computed here.
RawCues raw_cues(const Mesh& mesh, const FusionOptions& o, const GeometryCues* pre = nullptr) {
  check_options(o);
  validate_stage_inputs(mesh, "fusion");
  const auto hz = props::require(mesh, props::zernike, "fusion");
  const auto hp = props::require(mesh, props::patch, "fusion");
  const auto hf = props::require(mesh, props::saliency_foreground, "fusion");
  // the chain's map: kept aside by an earlier fusion, else the smooth stage's
  RawCues rc;
  const auto kept = props::find(mesh, props::saliency_chain);
  rc.again = kept && !run_record(mesh, "fusion").empty();
  const auto hs = rc.again ? *kept : props::require(mesh, props::saliency, "fusion");
  if (!rc.again && !run_record(mesh, "prior").empty())
    throw InputError("fusion: meshsal.saliency already has the height prior mixed in (fuse before --height-prior)");
  if (pre) {
    if (pre->n_vertices != mesh.n_vertices() || pre->n_faces != mesh.n_faces())
      throw InputError("fusion: the mesh has " + std::to_string(mesh.n_vertices()) + " vertices and " +
                       std::to_string(mesh.n_faces()) + " faces, its geometric cues were made for " +
                       std::to_string(pre->n_vertices) + " and " + std::to_string(pre->n_faces));
    if (!same_geometry_options(pre->options, o))
      throw OptionError("fusion: the geometric cues were made with other radii or sample counts");
    rc.geo = pre;
  } else {
    rc.own = std::make_unique<const GeometryCues>(geometry_cues(mesh, o));
    rc.geo = rc.own.get();
  }
  const GeometryCues& gc = *rc.geo;
  const std::size_t nv = mesh.n_vertices();
  const std::vector<char>& active = gc.active;
  rc.patch.resize(nv);
  std::vector<int>& patch = rc.patch;
  int n_patches = 0;
  std::size_t dim = 0, in_patch = 0;
  for (std::size_t i = 0; i < nv; ++i) {
    const Mesh::VertexHandle v(static_cast<int>(i));
    patch[i] = mesh.property(hp, v);
    n_patches = std::max(n_patches, patch[i] + 1);
    in_patch += active[i] && patch[i] >= 0;
    // descriptors of one length and finite, maps finite: validate_stage_inputs
    if (active[i] && dim == 0) dim = mesh.property(hz, v).size();
  }
  if (n_patches == 0) throw InputError("fusion: meshsal.patch holds no patch");
  rc.vertex_steps = smoothing_iterations(double(in_patch) / double(n_patches), 1.0);
  const auto ring2 = patch_rings(mesh, patch, n_patches, rc.ring1);
  rc.coarse = scale_cues(gc.coarse, patch, n_patches, gc.area, active, ring2);
  {
    Field z;
    z.d = dim;
    z.rows.assign(dim, 0.0f);  // for a vertex whose descriptor has another length (none passes validation)
    z.row_ptr.resize(nv);
#pragma omp parallel for schedule(static, 4096)
    for (std::size_t i = 0; i < nv; ++i) {  // each vertex its own entry
      const auto& zi = mesh.property(hz, Mesh::VertexHandle(static_cast<int>(i)));
      z.row_ptr[i] = zi.size() == dim ? zi.data() : z.rows.data();
    }
    rc.fine = scale_cues(z, patch, n_patches, gc.area, active, ring2);
  }
  rc.chain.resize(nv), rc.foreground.resize(nv);
  for (std::size_t i = 0; i < nv; ++i) {
    const Mesh::VertexHandle v(static_cast<int>(i));
    rc.chain[i] = mesh.property(hs, v), rc.foreground[i] = mesh.property(hf, v);
  }
  return rc;
}

// Cue k, z-scored over the vertices in a face (cue 12: cue 0's z-score times the spread), into c.
void column(const RawCues& rc, int k, std::vector<double>& c) {
  const std::size_t nv = rc.patch.size();
  c.assign(nv, 0.0);
  auto per_patch = [&](const std::vector<double>& pv) {
    for (std::size_t i = 0; i < nv; ++i) c[i] = rc.patch[i] >= 0 ? pv[static_cast<std::size_t>(rc.patch[i])] : 0.0;
  };
  switch (k) {
    case 0: case 12: c = rc.geo->abs_h; break;
    case 1: for (std::size_t i = 0; i < nv; ++i) c[i] = std::log(rc.geo->abs_h[i] + rc.geo->eps); break;
    case 2: for (std::size_t i = 0; i < nv; ++i) c[i] = rc.chain[i]; break;
    case 3: for (std::size_t i = 0; i < nv; ++i) c[i] = rc.foreground[i]; break;
    case 4: c = rc.fine.distance; break;
    case 5: per_patch(rc.fine.rarity); break;
    case 6: per_patch(rc.fine.global); break;
    case 7: per_patch(rc.fine.local); break;
    case 8: c = rc.coarse.distance; break;
    case 9: per_patch(rc.coarse.rarity); break;
    case 10: per_patch(rc.coarse.global); break;
    case 11: per_patch(rc.coarse.local); break;
    case 13: c = rc.geo->protrusion; break;
    case 14: c = rc.geo->coarse_protrusion; break;
    default: throw std::logic_error("fusion: no cue " + std::to_string(k));
  }
  zscore(c, rc.geo->active);
  if (k == 12)
    for (double& x : c) x *= rc.geo->spread;
}

// A patch cue (z-scored, per vertex): its patch means averaged kPatchSteps times over the patch
// graph (each patch with its neighbours, unweighted), given back to the vertices and averaged over
// the vertex rings as the smooth stage's explicit rule at spread 1 does. Linear in the cue.
void smooth_patch_cue(const Mesh& mesh, const RawCues& rc, std::vector<double>& x) {
  const std::size_t np = rc.ring1.size(), nv = x.size();
  std::vector<double> p(np, 0.0), cnt(np, 0.0), next(np);
  for (std::size_t i = 0; i < nv; ++i)
    if (rc.geo->active[i] && rc.patch[i] >= 0) p[static_cast<std::size_t>(rc.patch[i])] += x[i], cnt[static_cast<std::size_t>(rc.patch[i])] += 1;
  for (std::size_t q = 0; q < np; ++q) p[q] = cnt[q] > 0 ? p[q] / cnt[q] : 0.0;
  for (int step = 0; step < kPatchSteps; ++step) {
    for (std::size_t q = 0; q < np; ++q) {
      double sum = p[q];
      for (int r : rc.ring1[q]) sum += p[static_cast<std::size_t>(r)];
      next[q] = sum / double(1 + rc.ring1[q].size());
    }
    p.swap(next);
  }
  for (std::size_t i = 0; i < nv; ++i) x[i] = rc.geo->active[i] && rc.patch[i] >= 0 ? p[static_cast<std::size_t>(rc.patch[i])] : 0.0;
  explicit_smoothing(mesh, x, rc.vertex_steps);
  for (std::size_t i = 0; i < nv; ++i)
    if (!rc.geo->active[i]) x[i] = 0.0;
}

}  // namespace

std::vector<double> fusion_cues(const Mesh& mesh, const FusionOptions& o, FusionResult* result) {
  RawCues rc = raw_cues(mesh, o);
  const std::size_t nv = mesh.n_vertices();
  std::vector<double> out(nv * kFusionCues);
  std::vector<double> c;
  for (int k = 0; k < kFusionCues; ++k) {
    column(rc, k, c);
    if (kPatchCue[static_cast<std::size_t>(k)]) smooth_patch_cue(mesh, rc, c);
    for (std::size_t i = 0; i < nv; ++i) out[i * kFusionCues + static_cast<std::size_t>(k)] = c[i];
  }
  if (result) result->coarse_samples = rc.geo->coarse_samples;
  return out;
}

struct FusionGeometry::Impl {
  GeometryCues cues;
  double seconds = 0;
};

FusionGeometry::FusionGeometry(const Mesh& mesh, const FusionOptions& o) : impl_(std::make_unique<Impl>()) {
  Timer timer;
  impl_->cues = geometry_cues(mesh, o);
  impl_->seconds = timer.seconds();
}
FusionGeometry::FusionGeometry(FusionGeometry&&) noexcept = default;
FusionGeometry& FusionGeometry::operator=(FusionGeometry&&) noexcept = default;
FusionGeometry::~FusionGeometry() = default;

struct FusionGeometryAccess {
  static const FusionGeometry::Impl& of(const FusionGeometry& g) {
    if (!g.impl_) throw std::logic_error("fusion: a FusionGeometry used after it was moved from");
    return *g.impl_;
  }
};

namespace {

FusionResult fuse_with(Mesh& mesh, const FusionOptions& o, const FusionGeometry* geometry) {
  Timer timer;
  FusionResult res;
  const RawCues rc = raw_cues(mesh, o, geometry ? &FusionGeometryAccess::of(*geometry).cues : nullptr);
  const double ahead = geometry ? FusionGeometryAccess::of(*geometry).seconds : 0.0;
  res.coarse_samples = rc.geo->coarse_samples;
  const std::size_t nv = mesh.n_vertices();
  // Σ w_k cue_k with the patch cues summed first and smoothed once (the smoothing is linear: the
  // same map as smoothing each, fusion_cues, to rounding)
  std::vector<double> s(nv, 0.0), patch_part(nv, 0.0), c;
  for (int k = 0; k < kFusionCues; ++k) {
    auto& dst = kPatchCue[static_cast<std::size_t>(k)] ? patch_part : s;
    const double w = o.weights[static_cast<std::size_t>(k)];
    if (w == 0.0) continue;  // spread_curvature's built-in weight
    column(rc, k, c);
    for (std::size_t i = 0; i < nv; ++i) dst[i] += w * c[i];
  }
  smooth_patch_cue(mesh, rc, patch_part);
  for (std::size_t i = 0; i < nv; ++i) s[i] += patch_part[i];
  const std::vector<char>& active = rc.geo->active;
  minmax_normalise(s, active, &res.min_value, &res.max_value);
  // keep the chain's map (unless an earlier fusion already did) and write the fused one
  const auto hs = props::get_or_add(mesh, props::saliency);
  if (!rc.again) {
    const auto hc = props::get_or_add(mesh, props::saliency_chain);
    for (auto v : mesh.vertices()) mesh.property(hc, v) = mesh.property(hs, v);
  }
  for (std::size_t i = 0; i < nv; ++i)
    mesh.property(hs, Mesh::VertexHandle(static_cast<int>(i))) = active[i] ? static_cast<float>(s[i]) : 0.0f;
  RunRecord rec("fusion");
  const auto& names = fusion_cue_names();
  for (int k = 0; k < kFusionCues; ++k) rec.option(std::string("w_") + names[static_cast<std::size_t>(k)], o.weights[static_cast<std::size_t>(k)]);
  rec.option("coarse_radius", o.coarse_radius)
      .option("protrusion_radius", o.protrusion_radius)
      .option("coarse_max_vertices", static_cast<long long>(o.coarse_max_vertices))
      .option("coarse_samples", static_cast<long long>(o.coarse_samples))
      .option("coarse_share_spacing", o.coarse_share_spacing)
      .result("coarse_samples", static_cast<long long>(res.coarse_samples))
      .result("min_value", res.min_value)
      .result("max_value", res.max_value);
  store_run_record(mesh, rec);
  std::ostringstream msg;
  msg << "fusion: " << kFusionCues << " cues, coarse descriptors at " << res.coarse_samples << " vertices, ";
  if (geometry) msg << ahead << " s ahead + ";
  msg << timer.seconds() << " s";
  log_info(msg.str());
  return res;
}

}  // namespace

FusionResult fuse(Mesh& mesh, const FusionOptions& o) { return fuse_with(mesh, o, nullptr); }

FusionResult fuse(Mesh& mesh, const FusionOptions& o, const FusionGeometry& geometry) {
  return fuse_with(mesh, o, &geometry);
}

FusionNormalEquations fusion_normal_equations(const std::vector<double>& X, const std::vector<double>& g) {
  if (X.size() != g.size() * kFusionCues) throw InputError("train_fusion: cues and ground truth differ in length");
  constexpr int n = kFusionCues + 1;  // + intercept
  FusionNormalEquations e;
  e.a.assign(std::size_t(n) * n, 0.0), e.b.assign(n, 0.0);
  double sum = 0, cnt = 0;
  for (double v : g)
    if (std::isfinite(v)) sum += v, cnt += 1;
  if (cnt < 2) return e;
  const double mean = sum / cnt;
  double var = 0;
  for (double v : g)
    if (std::isfinite(v)) var += (v - mean) * (v - mean);
  const double sd = std::sqrt(var / cnt);
  if (!(sd > 0)) return e;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(n);
  Eigen::VectorXd row(n);
  for (std::size_t i = 0; i < g.size(); ++i) {
    if (!std::isfinite(g[i])) continue;
    for (int k = 0; k < kFusionCues; ++k) row[k] = X[i * kFusionCues + static_cast<std::size_t>(k)];
    row[kFusionCues] = 1.0;
    A.noalias() += row * row.transpose();
    b += row * ((g[i] - mean) / sd);
  }
  Eigen::Map<Eigen::MatrixXd>(e.a.data(), n, n) = A / cnt;
  Eigen::Map<Eigen::VectorXd>(e.b.data(), n) = b / cnt;
  e.used = true;
  return e;
}

namespace {

// train_fusion's options resolved (before any work): the cues fitted, and the further ridges.
struct ResolvedFit {
  std::array<bool, kFusionCues> fitted;
  std::vector<std::pair<int, double>> extra_ridge;
};

ResolvedFit resolve_fit(double ridge, const std::vector<std::string>& held_at_zero,
                        const std::vector<std::pair<std::string, double>>& cue_ridge) {
  if (!(ridge >= 0) || !std::isfinite(ridge)) throw OptionError("train_fusion: the ridge must be >= 0");
  ResolvedFit r;
  std::array<bool, kFusionCues>& fitted = r.fitted;
  fitted.fill(true);
  for (const std::string& name : held_at_zero) {
    const int k = fusion_cue_index(name);
    if (k < 0) throw OptionError("train_fusion: unknown cue '" + name + "'");
    fitted[static_cast<std::size_t>(k)] = false;
  }
  for (const auto& [name, extra] : cue_ridge) {
    const int k = fusion_cue_index(name);
    if (k < 0) throw OptionError("train_fusion: unknown cue '" + name + "'");
    if (!(extra >= 0) || !std::isfinite(extra)) throw OptionError("train_fusion: the ridge of cue '" + name + "' must be >= 0");
    r.extra_ridge.emplace_back(k, extra);
  }
  return r;
}

}  // namespace

std::array<double, kFusionCues> solve_fusion(const std::vector<const FusionNormalEquations*>& meshes, double ridge,
                                             const std::vector<std::string>& held_at_zero,
                                             const std::vector<std::pair<std::string, double>>& cue_ridge) {
  const auto [fitted, extra_ridge] = resolve_fit(ridge, held_at_zero, cue_ridge);
  constexpr int n = kFusionCues + 1;  // + intercept
  Eigen::MatrixXd XtX = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd Xty = Eigen::VectorXd::Zero(n);
  for (const FusionNormalEquations* e : meshes) {
    if (!e->used) continue;
    XtX += Eigen::Map<const Eigen::MatrixXd>(e->a.data(), n, n);
    Xty += Eigen::Map<const Eigen::VectorXd>(e->b.data(), n);
  }
  for (int k = 0; k < kFusionCues; ++k)  // a cue held at 0: as if its column were zero
    if (!fitted[static_cast<std::size_t>(k)]) XtX.row(k).setZero(), XtX.col(k).setZero(), Xty[k] = 0.0;
  XtX.diagonal().array() += ridge;
  for (const auto& [k, extra] : extra_ridge) XtX(k, k) += extra;
  const Eigen::VectorXd w = XtX.ldlt().solve(Xty);
  std::array<double, kFusionCues> out{};
  for (int k = 0; k < kFusionCues; ++k) out[static_cast<std::size_t>(k)] = fitted[static_cast<std::size_t>(k)] ? w[k] : 0.0;
  return out;
}

std::array<double, kFusionCues> train_fusion(const std::vector<std::vector<double>>& cues,
                                             const std::vector<std::vector<double>>& target, double ridge,
                                             const std::vector<std::string>& held_at_zero,
                                             const std::vector<std::pair<std::string, double>>& cue_ridge) {
  if (cues.size() != target.size() || cues.empty()) throw InputError("train_fusion: one cue matrix per ground truth needed");
  resolve_fit(ridge, held_at_zero, cue_ridge);  // the options' errors before any work
  std::vector<FusionNormalEquations> e;
  for (std::size_t m = 0; m < cues.size(); ++m) e.push_back(fusion_normal_equations(cues[m], target[m]));
  std::vector<const FusionNormalEquations*> p;
  for (const auto& x : e) p.push_back(&x);
  return solve_fusion(p, ridge, held_at_zero, cue_ridge);
}

void write_fusion_weights(const std::array<double, kFusionCues>& w, const std::string& path) {
  write_atomically(path, [&](std::ostream& out) {
    out << "# meshsal fusion weights (meshsal/fusion.h): cue weight\n";
    const auto& names = fusion_cue_names();
    for (int k = 0; k < kFusionCues; ++k) {
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.6g", w[static_cast<std::size_t>(k)]);
      out << names[static_cast<std::size_t>(k)] << " " << buf << "\n";
    }
  });
}

std::array<double, kFusionCues> read_fusion_weights(const std::string& path) {
  constexpr std::size_t kFirstLaterCue = 12;  // spread_curvature
  std::ifstream in(path);
  if (!in) throw IOError("cannot open " + path);
  std::array<double, kFusionCues> w{};
  std::array<bool, kFusionCues> seen{};
  const auto& names = fusion_cue_names();
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.erase(hash);
    std::istringstream ls(line);
    std::string name;
    if (!(ls >> name)) continue;
    double value;
    std::string rest;
    if (!(ls >> value) || (ls >> rest) || !std::isfinite(value))
      throw InputError(path + " line " + std::to_string(lineno) + ": expected 'cue weight'");
    const int index = fusion_cue_index(name);
    if (index < 0) throw InputError(path + " line " + std::to_string(lineno) + ": unknown cue '" + name + "'");
    const auto k = static_cast<std::size_t>(index);
    if (seen[k]) throw InputError(path + " line " + std::to_string(lineno) + ": cue '" + name + "' given twice");
    seen[k] = true, w[k] = value;
  }
  // a file written before spread_curvature and the protrusions existed (the last three cues)
  // names the others only: those get 0
  for (std::size_t k = 0; k < kFirstLaterCue; ++k)
    if (!seen[k]) throw InputError(path + ": no weight for cue '" + names[k] + "'");
  return w;
}

}  // namespace meshsal
