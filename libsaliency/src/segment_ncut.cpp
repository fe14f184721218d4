// The Ncut segments: spectral relaxation, Yu & Shi discretisation, multilevel coarsening,
// Ncut-decreasing boundary refinement and the clean-up into connected segments.

// Eigen's own thread parallelism would make the floating-point sums, and so the ids, depend on
// the thread count; the solves here are small or memory bound anyway.
#define EIGEN_DONT_PARALLELIZE

#include "cholmod_messages.h"
#include "segment_graph.h"
#include "kernels.h"

#include <meshsal/error.h>
#include <meshsal/log.h>

#include <Eigen/CholmodSupport>
#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <Spectra/SymEigsShiftSolver.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <sstream>
#include <string>

namespace meshsal {
namespace detail {

void product_row_argmax(const double* X, int n, int k, const double* R, int* label) {
  // by blocks of 64 rows: X's rows times R = (Rᵀ)ᵀ, R's column c being Bᵀ's row c
  constexpr int kRows = 64;
  std::vector<double> block(static_cast<std::size_t>(kRows) * static_cast<std::size_t>(k));  // column-major
  for (int i0 = 0; i0 < n; i0 += kRows) {
    const int rows = std::min(kRows, n - i0);
    product_abt(X + i0, n, rows, R, k, 1, k, k, block.data());
    for (int i = 0; i < rows; ++i) {
      int best = 0;
      for (int c = 1; c < k; ++c)
        if (block[static_cast<std::size_t>(c) * rows + i] > block[static_cast<std::size_t>(best) * rows + i]) best = c;
      label[i0 + i] = best;
    }
  }
}

namespace {

using SparseMatrix = Eigen::SparseMatrix<double>;
using Triplet = Eigen::Triplet<double>;

// Up to this many nodes the normalised affinity is decomposed densely (exact, and faster than
// Lanczos at this size).
constexpr int kDenseEigenMaxNodes = 600;
// Shift of the shift-invert: slightly below the smallest eigenvalue (0) of the normalised
// Laplacian, so that (1 − σ)D − W is positive definite and the wanted eigenvalues, the smallest,
// become the largest of the inverse.
constexpr double kShift = -1e-5;

// y = (L − σI)⁻¹ x for the normalised Laplacian L = I − D^-1/2 W D^-1/2, computed as
// D^1/2 ((1 − σ)D − W)⁻¹ D^1/2 x, with one sparse Cholesky factorisation (CHOLMOD).
class ShiftInvertLaplacian {
public:
  using Scalar = double;
  ShiftInvertLaplacian(const SparseMatrix& W, const Eigen::VectorXd& degree)
      : W_(W), sqrt_degree_(degree.cwiseSqrt()) {}
  Eigen::Index rows() const { return W_.rows(); }
  Eigen::Index cols() const { return W_.cols(); }
  void set_shift(double sigma) {
    SparseMatrix M = -W_;
    for (Eigen::Index i = 0; i < M.rows(); ++i)
      M.coeffRef(i, i) += (1.0 - sigma) * sqrt_degree_[i] * sqrt_degree_[i];
    detail::route_cholmod_messages();
    solver_.compute(M);
    if (solver_.info() != Eigen::Success)
      throw SolverError("segment: the Cholesky factorisation of the Ncut graph failed");
  }
  void perform_op(const double* x_in, double* y_out) const {
    Eigen::Map<const Eigen::VectorXd> x(x_in, rows());
    Eigen::Map<Eigen::VectorXd> y(y_out, rows());
    y = sqrt_degree_.cwiseProduct(solver_.solve(sqrt_degree_.cwiseProduct(x)).eval());
  }

private:
  const SparseMatrix& W_;
  Eigen::VectorXd sqrt_degree_;
  Eigen::CholmodSupernodalLLT<SparseMatrix, Eigen::Lower> solver_;
};

// The k leading eigenvectors of D^-1/2 W D^-1/2 for a connected graph (W symmetric, with its
// diagonal offset, so every degree is positive).
Eigen::MatrixXd leading_eigenvectors(const SparseMatrix& W, int k) {
  const int n = static_cast<int>(W.rows());
  Eigen::VectorXd degree = W * Eigen::VectorXd::Ones(n);
  if (n <= std::max(kDenseEigenMaxNodes, 2 * k + 2)) {
    const Eigen::VectorXd s = degree.cwiseSqrt().cwiseInverse();
    const Eigen::MatrixXd A = s.asDiagonal() * Eigen::MatrixXd(W) * s.asDiagonal();
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(A);
    if (eig.info() != Eigen::Success) throw SolverError("segment: the dense eigensolver failed");
    return eig.eigenvectors().rightCols(k);  // eigenvalues ascend
  }
  ShiftInvertLaplacian op(W, degree);
  const int ncv = std::min(n, std::max(2 * k + 1, k + 32));
  Spectra::SymEigsShiftSolver<ShiftInvertLaplacian> eigs(op, k, ncv, kShift);
  eigs.init();  // fixed-seed start vector: deterministic
  eigs.compute(Spectra::SortRule::LargestMagn, 1000, 1e-7, Spectra::SortRule::SmallestAlge);
  if (eigs.info() != Spectra::CompInfo::Successful)
    throw SolverError("segment: the Lanczos eigensolver did not converge (" + std::to_string(n) +
                      " nodes, " + std::to_string(k) + " vectors)");
  return eigs.eigenvectors();
}

// Yu & Shi 2003, "Multiclass spectral clustering": the orthogonal rotation R of the
// row-normalised eigenvectors X that brings X·R closest to a cluster indicator matrix, by
// alternating the discrete labels (row argmax) and R (from an SVD). Yu & Shi start from a
// random row; here the first node's row, then each time the row most orthogonal to those chosen.
std::vector<int> discretise(Eigen::MatrixXd X) {
  const Eigen::Index n = X.rows(), k = X.cols();
  for (Eigen::Index i = 0; i < n; ++i) {
    const double norm = X.row(i).norm();
    if (norm > 0) X.row(i) /= norm;
  }
  Eigen::MatrixXd R(k, k);
  R.col(0) = X.row(0).transpose();
  Eigen::VectorXd closeness = Eigen::VectorXd::Zero(n);
  for (Eigen::Index j = 1; j < k; ++j) {
    closeness += (X * R.col(j - 1)).cwiseAbs();
    Eigen::Index best;
    closeness.minCoeff(&best);
    R.col(j) = X.row(best).transpose();
  }
  std::vector<int> label(n, 0);
  double last = -1;
  for (int iteration = 0; iteration < 100; ++iteration) {
    product_row_argmax(X.data(), static_cast<int>(n), static_cast<int>(k), R.data(), label.data());
    Eigen::MatrixXd B = Eigen::MatrixXd::Zero(k, k);  // indicatorᵀ · X
    for (Eigen::Index i = 0; i < n; ++i) B.row(label[i]) += X.row(i);
    Eigen::BDCSVD<Eigen::MatrixXd> svd(B, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const double objective = svd.singularValues().sum();
    if (std::abs(objective - last) < 1e-9 * static_cast<double>(n)) break;
    last = objective;
    R = svd.matrixV() * svd.matrixU().transpose();
  }
  return label;
}

// Normalised cut term of one segment; a segment of zero volume contributes nothing.
double term(double cut, double vol) { return vol > 0 ? cut / vol : 0.0; }

// Greedy Ncut descent: sweeps over the vertices, moving a vertex to the neighbouring segment that
// lowers the k-way Ncut most, until a sweep moves nothing. Sequential, so deterministic. Returns
// the number of sweeps that moved something.
int refine(const VertexGraph& g, std::vector<int>& label, int passes) {
  int k = 0;
  for (int l : label) k = std::max(k, l + 1);
  std::vector<double> cut(k, 0.0), vol(k, 0.0);
  std::vector<int> size(k, 0);
  for (int v = 0; v < g.n(); ++v) {
    if (label[v] < 0) continue;
    ++size[label[v]];
    for (int e = g.start[v]; e < g.start[v + 1]; ++e) {
      vol[label[v]] += g.weight[e];
      if (label[g.adj[e]] != label[v]) cut[label[v]] += g.weight[e];
    }
  }
  std::vector<std::pair<int, double>> to;  // neighbouring segment, weight of v's edges into it
  for (int pass = 0; pass < passes; ++pass) {
    int moved = 0;
    for (int v = 0; v < g.n(); ++v) {
      const int a = label[v];
      if (a < 0 || size[a] == 1) continue;
      to.clear();
      double degree = 0, w_a = 0;
      bool boundary = false;
      for (int e = g.start[v]; e < g.start[v + 1]; ++e) {
        const int b = label[g.adj[e]];
        degree += g.weight[e];
        if (b == a) {
          w_a += g.weight[e];
          continue;
        }
        boundary = true;
        auto it = std::find_if(to.begin(), to.end(), [b](const auto& p) { return p.first == b; });
        if (it == to.end()) to.emplace_back(b, g.weight[e]);
        else it->second += g.weight[e];
      }
      if (!boundary) continue;
      const double cut_a = cut[a] + 2 * w_a - degree, vol_a = vol[a] - degree;
      int best = -1;
      double best_delta = -1e-12, best_cut_b = 0;
      for (const auto& [b, w_b] : to) {
        const double cut_b = cut[b] + degree - 2 * w_b;
        const double delta = term(cut_a, vol_a) + term(cut_b, vol[b] + degree) -
                             term(cut[a], vol[a]) - term(cut[b], vol[b]);
        if (delta < best_delta) best = b, best_delta = delta, best_cut_b = cut_b;
      }
      if (best < 0) continue;
      cut[a] = cut_a, vol[a] = vol_a, --size[a];
      cut[best] = best_cut_b, vol[best] += degree, ++size[best];
      label[v] = best;
      ++moved;
    }
    if (moved == 0) return pass;
  }
  return passes;
}

// Splits the segments into connected pieces and merges the pieces smaller than `min_area` into
// the adjacent piece with the longest shared boundary, smallest first. Pieces are connected and
// only adjacent ones merge, so every result is connected. Returns the number of segments, with
// ids ordered by each segment's smallest vertex.
int clean_up(const VertexGraph& g, std::vector<int>& label, double min_area) {
  std::vector<int> piece;
  const int n_pieces = connected_pieces(g, label, piece);
  std::vector<double> area(n_pieces, 0.0);
  for (int v = 0; v < g.n(); ++v)
    if (piece[v] >= 0) area[piece[v]] += g.area[v];
  // shared boundary length between adjacent pieces, one map per piece (kept for roots only)
  std::vector<std::map<int, double>> border(n_pieces);
  for (int v = 0; v < g.n(); ++v)
    for (int e = g.start[v]; e < g.start[v + 1]; ++e) {
      const int p = piece[v], q = piece[g.adj[e]];
      if (p != q) border[p][q] += g.length(v, e);
    }
  std::vector<int> parent(n_pieces);
  std::iota(parent.begin(), parent.end(), 0);
  auto root = [&](int p) {
    while (parent[p] != p) p = parent[p] = parent[parent[p]];
    return p;
  };
  std::vector<int> order(n_pieces);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return area[a] < area[b]; });
  std::map<int, double> shared;  // current root -> boundary length with the piece being merged
  for (int p : order) {
    if (root(p) != p || area[p] >= min_area) continue;
    // the map names pieces as they were; sum its lengths by their current roots
    shared.clear();
    for (const auto& [q, length] : border[p])
      if (root(q) != p) shared[root(q)] += length;
    int target = -1;
    double longest = -1;
    for (const auto& [r, length] : shared)
      if (length > longest) target = r, longest = length;
    if (target < 0) continue;  // a whole component: it stays a segment of its own
    parent[p] = target;
    area[target] += area[p];
    for (const auto& [r, length] : shared)
      if (r != target) border[target][r] += length;
    border[p].clear();
  }
  std::vector<int> id(n_pieces, -1);
  int count = 0;
  for (int p = 0; p < n_pieces; ++p)  // pieces are numbered by smallest vertex
    if (id[root(p)] < 0) id[root(p)] = count++;
  for (int v = 0; v < g.n(); ++v) label[v] = piece[v] < 0 ? -1 : id[root(piece[v])];
  return count;
}

// Ncut of one connected graph into k parts: relaxation and discretisation.
std::vector<int> spectral_ncut(const SparseMatrix& W, int k) {
  if (k <= 1) return std::vector<int>(W.rows(), 0);
  return discretise(leading_eigenvectors(W, k));
}

// The coarse graph of one component: cell i's row sums, over its vertices v (in the order of
// `vs`), `diagonal_offset` into (i, i) and each edge's weight into (i, cell of its end), in the
// edges' order. These are the sums SparseMatrix::setFromTriplets makes of those triplets (each
// entry's values in triplet order, from the first), gathered a row at a time, so that the
// triplets of every vertex edge are not held at once (~16 bytes an edge: 420 MB at 2 M vertices).
SparseMatrix coarse_graph(const VertexGraph& g, const std::vector<int>& vs, const std::vector<int>& cell,
                          int n_cells, double diagonal_offset) {
  std::vector<int> first(static_cast<std::size_t>(n_cells) + 1, 0), by_cell(vs.size());
  for (int v : vs) ++first[static_cast<std::size_t>(cell[v]) + 1];
  for (int i = 0; i < n_cells; ++i) first[i + 1] += first[i];
  {
    std::vector<int> next(first.begin(), first.end() - 1);
    for (int v : vs) by_cell[static_cast<std::size_t>(next[cell[v]]++)] = v;  // stable: vs order
  }
  std::vector<double> sum(static_cast<std::size_t>(n_cells));
  std::vector<int> seen(static_cast<std::size_t>(n_cells), -1), cols;
  std::vector<Triplet> t;
  for (int i = 0; i < n_cells; ++i) {
    cols.clear();
    auto add = [&](int j, double w) {
      if (seen[j] != i) seen[j] = i, sum[j] = w, cols.push_back(j);
      else sum[j] += w;
    };
    for (int k = first[i]; k < first[i + 1]; ++k) {
      const int v = by_cell[static_cast<std::size_t>(k)];
      add(i, diagonal_offset);
      for (int e = g.start[v]; e < g.start[v + 1]; ++e) add(cell[g.adj[e]], g.weight[e]);
    }
    std::sort(cols.begin(), cols.end());
    for (int j : cols) t.emplace_back(i, j, sum[j]);
  }
  SparseMatrix W(n_cells, n_cells);
  W.setFromTriplets(t.begin(), t.end());
  return W;
}

}  // namespace

std::vector<int> ncut_segments(const VertexGraph& g, const SegmentOptions& o, SegmentsInfo& info) {
  Timer timer;
  const int n = g.n();
  std::vector<int> on_face(n), component;
  int nodes = 0;
  for (int v = 0; v < n; ++v) on_face[v] = g.isolated(v) ? -1 : 0, nodes += !g.isolated(v);
  const int n_components = connected_pieces(g, on_face, component);
  info.components = n_components;

  int k = o.segments;
  if (k > nodes) {
    log_warning("segment: " + std::to_string(k) + " segments requested, the mesh has " +
                std::to_string(nodes) + " vertices on faces: using " + std::to_string(nodes));
    k = nodes;
  }
  if (k < n_components) {
    log_warning("segment: " + std::to_string(k) + " segments requested, the mesh has " +
                std::to_string(n_components) + " connected components: one segment each");
    k = n_components;
  }

  std::vector<std::vector<int>> members(n_components);
  std::vector<double> comp_area(n_components, 0.0);
  double total_area = 0;
  for (int v = 0; v < n; ++v)
    if (component[v] >= 0) {
      members[component[v]].push_back(v);
      comp_area[component[v]] += g.area[v];
      total_area += g.area[v];
    }
  std::vector<int> comp_nodes(n_components);
  for (int c = 0; c < n_components; ++c) comp_nodes[c] = static_cast<int>(members[c].size());
  const std::vector<int> comp_k = apportion(comp_area, k, 1, comp_nodes);

  auto multilevel = [&](int c) {
    switch (o.method) {
      case SegmentMethod::Direct: return false;
      case SegmentMethod::Multilevel: return comp_nodes[c] > o.supervertices;
      case SegmentMethod::Auto: break;
    }
    return comp_nodes[c] > o.multilevel_above;
  };

  // supervertices grow in a metric where crossing a crease is long, so that cells stop at
  // creases and the projected segment boundaries can follow them
  const EdgeCost cell_cost{o.crease_cost};  // length·(1 + crease_cost·(1 − w)), edge by edge
  std::vector<int> label(n, -1), local(n, -1);
  std::vector<SeedNode> node;  // made for the first multilevel component
  std::vector<int> cell(n);
  int offset = 0;
  for (int c = 0; c < n_components; ++c) {
    const std::vector<int>& vs = members[c];
    const int kc = comp_k[c];
    std::vector<int> part;
    if (kc <= 1) {
      part.assign(vs.size(), 0);
    } else if (multilevel(c)) {
      // supervertices: this component's share of the coarse nodes, at least 4 per segment
      const double share = static_cast<double>(o.supervertices) * comp_nodes[c] / nodes;
      const int coarse = std::min(comp_nodes[c], std::max(4 * kc, static_cast<int>(std::lround(share))));
      if (node.empty()) node = seed_nodes(component);
      const std::vector<int> seeds = farthest_point_seeds(g, cell_cost, vs, c, coarse, node);
      for (int v : vs) cell[v] = node[v].nearest;
      info.coarse_nodes += static_cast<int>(seeds.size());
      const SparseMatrix W = coarse_graph(g, vs, cell, static_cast<int>(seeds.size()), o.diagonal_offset);
      log_debug("segment: " + std::to_string(seeds.size()) + " supervertices (" +
                std::to_string(timer.seconds()) + " s)");
      const std::vector<int> coarse_part = spectral_ncut(W, std::min<int>(kc, static_cast<int>(seeds.size())));
      part.resize(vs.size());
      for (std::size_t i = 0; i < vs.size(); ++i) part[i] = coarse_part[cell[vs[i]]];
    } else {
      for (std::size_t i = 0; i < vs.size(); ++i) local[vs[i]] = static_cast<int>(i);
      std::vector<Triplet> t;
      for (std::size_t i = 0; i < vs.size(); ++i) {
        const int v = vs[i];
        t.emplace_back(static_cast<int>(i), static_cast<int>(i), o.diagonal_offset);
        for (int e = g.start[v]; e < g.start[v + 1]; ++e) t.emplace_back(static_cast<int>(i), local[g.adj[e]], g.weight[e]);
      }
      SparseMatrix W(static_cast<int>(vs.size()), static_cast<int>(vs.size()));
      W.setFromTriplets(t.begin(), t.end());
      part = spectral_ncut(W, kc);
    }
    for (std::size_t i = 0; i < vs.size(); ++i) label[vs[i]] = offset + part[i];
    offset += kc;
  }

  std::ostringstream msg;
  msg << "segment: Ncut " << ncut_of(g, label) << " after the discretisation (" << timer.seconds()
      << " s)";
  const int passes = refine(g, label, o.refine_passes);
  msg << ", " << ncut_of(g, label) << " after " << passes << " refinement sweeps (" << timer.seconds()
      << " s)";
  info.count = clean_up(g, label, o.min_fragment * total_area / k);
  msg << ", " << ncut_of(g, label) << " after the clean-up (" << timer.seconds() << " s)";
  log_debug(msg.str());
  return label;
}

}  // namespace detail
}  // namespace meshsal
