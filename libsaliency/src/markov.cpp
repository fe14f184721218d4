#include <meshsal/error.h>
#include <meshsal/log.h>
#include <meshsal/markov.h>

#include "cholmod_messages.h"
#include "simd.h"

#include <Eigen/CholmodSupport>
#include <Eigen/Dense>
#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCore>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>
#include <limits>
#include <numeric>
#include <string>

#ifdef __linux__
#include <sys/mman.h>
#endif

namespace meshsal {

namespace {

std::string format_g(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

using SparseMatrix = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;

// Conjugate gradients stop when every absorbed time is within this relative error (see below).
constexpr double kCgTolerance = 1e-13;

int find_root(std::vector<int>& parent, int x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

void check_graph(const AffinityGraph& g) {
  const int n = g.size();
  for (double w : g.self_loop)
    if (!(w >= 0.0) || !std::isfinite(w)) throw OptionError("absorbed_time: a self-loop weight is negative or not finite");
  for (const WeightedEdge& e : g.edges) {
    if (e.i < 0 || e.j < 0 || e.i >= n || e.j >= n)
      throw OptionError("absorbed_time: edge (" + std::to_string(e.i) + ", " + std::to_string(e.j) +
                        ") has a node out of range [0, " + std::to_string(n) + ")");
    if (e.i == e.j) throw OptionError("absorbed_time: edge (" + std::to_string(e.i) + ", " +
                                      std::to_string(e.j) + ") is a self-loop; use self_loop");
    if (!(e.weight >= 0.0) || !std::isfinite(e.weight))
      throw OptionError("absorbed_time: an edge weight is negative or not finite");
  }
}

// The lower triangle (or, for CG, the full matrix) of D − W restricted to the solved nodes
// (`index` maps a node to its row, -1 for the unsolved), assembled column by column in CSC form:
// much faster than triplets for the millions of entries of a near-dense graph. Rows are sorted
// within each column, as CHOLMOD and Eigen expect, and repeated pairs are added up.
SparseMatrix assemble(const std::vector<WeightedEdge>& edges, const std::vector<int>& index,
                      const std::vector<double>& diagonal, bool full) {
  const int m = static_cast<int>(diagonal.size());
  std::vector<int> count(static_cast<std::size_t>(m) + 1, 1);  // the diagonal
  for (const WeightedEdge& e : edges) {
    if (e.weight <= 0.0) continue;
    const int a = index[e.i], b = index[e.j];
    if (a < 0) continue;  // both ends share a component, so b < 0 too
    ++count[std::min(a, b)];
    if (full) ++count[std::max(a, b)];
  }
  SparseMatrix M(m, m);
  M.resizeNonZeros(std::accumulate(count.begin(), count.end() - 1, 0));
  int* outer = M.outerIndexPtr();
  outer[0] = 0;
  for (int c = 0; c < m; ++c) outer[c + 1] = outer[c] + count[c];
  std::vector<int> next(outer, outer + m);
  int* inner = M.innerIndexPtr();
  double* value = M.valuePtr();
  for (int c = 0; c < m; ++c) inner[next[c]] = c, value[next[c]++] = diagonal[c];
  for (const WeightedEdge& e : edges) {
    if (e.weight <= 0.0) continue;
    const int a = index[e.i], b = index[e.j];
    if (a < 0) continue;
    const int lo = std::min(a, b), hi = std::max(a, b);
    inner[next[lo]] = hi, value[next[lo]++] = -e.weight;
    if (full) inner[next[hi]] = lo, value[next[hi]++] = -e.weight;
  }
  // Sort each column by row and add up repeated pairs.
  std::vector<std::pair<int, double>> col;
  int write = 0;
  for (int c = 0; c < m; ++c) {
    col.assign({});
    for (int k = outer[c]; k < outer[c + 1]; ++k) col.emplace_back(inner[k], value[k]);
    std::stable_sort(col.begin(), col.end(),
                     [](const auto& x, const auto& y) { return x.first < y.first; });
    outer[c] = write;
    for (std::size_t k = 0; k < col.size(); ++k) {
      if (k > 0 && col[k].first == col[k - 1].first) {
        value[write - 1] += col[k].second;
        continue;
      }
      inner[write] = col[k].first, value[write++] = col[k].second;
    }
  }
  outer[m] = write;
  M.resizeNonZeros(write);
  return M;
}

// The full matrix D − W restricted to the solved nodes, dense and symmetric (column-major, which
// for a symmetric matrix is also row-major): what both the conjugate gradients and the dense
// Cholesky read.
Eigen::MatrixXd assemble_dense(const std::vector<WeightedEdge>& edges, const std::vector<int>& index,
                               const std::vector<double>& diagonal, std::size_t* nonzeros) {
  const int m = static_cast<int>(diagonal.size());
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(m, m);
  double* data = M.data();
  const std::size_t ms = static_cast<std::size_t>(m);
  std::size_t pairs = 0;
  // Each pair into the upper triangle (rows in the edges' order: sequential writes), then the
  // lower triangle by a tiled transpose (a scattered write per edge would miss the cache each time).
  for (const WeightedEdge& e : edges) {
    if (e.weight <= 0.0) continue;
    const int a = index[e.i], b = index[e.j];
    if (a < 0) continue;
    data[static_cast<std::size_t>(std::min(a, b)) * ms + static_cast<std::size_t>(std::max(a, b))] -= e.weight;
    ++pairs;
  }
  constexpr int tile = 64;
#pragma omp parallel for schedule(dynamic, 1)
  for (int r0 = 0; r0 < m; r0 += tile)  // rows r of the lower triangle, r > c
    for (int c0 = 0; c0 <= r0; c0 += tile)
      for (int r = r0; r < std::min(m, r0 + tile); ++r)
        for (int c = c0; c < std::min(r, c0 + tile); ++c) data[static_cast<std::size_t>(r) * ms + c] = data[static_cast<std::size_t>(c) * ms + r];
  for (int c = 0; c < m; ++c) M(c, c) = diagonal[c];
  *nonzeros = pairs + static_cast<std::size_t>(m);
  return M;
}

// Deterministic serial dot product (fixed summation order whatever the thread count).
double dot(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  double s = 0.0;
  for (Eigen::Index i = 0; i < a.size(); ++i) s += a[i] * b[i];
  return s;
}

// out = M·x for the dense symmetric M: rows in parallel, each output element summed by one thread
// in column order (the simd lanes are fixed by the build, not by the thread count).
void dense_product(const Eigen::MatrixXd& M, const Eigen::VectorXd& x, Eigen::VectorXd& out) {
  const Eigen::Index m = M.rows();
  const double* data = M.data();
  const double* xs = x.data();
#pragma omp parallel for schedule(static)
  for (Eigen::Index i = 0; i < m; ++i) {
    const double* row = data + i * m;  // column i = row i (symmetric)
    double s = 0.0;
#pragma omp simd reduction(+ : s)
    for (Eigen::Index j = 0; j < m; ++j) s += row[j] * xs[j];
    out[i] = s;
  }
}

// Result of the preconditioned conjugate gradients.
struct CgOutcome {
  bool converged = false;
  int iterations = 0;
  double residual = 0.0;  // componentwise backward error of the returned x (see below)
};

// Jacobi-preconditioned conjugate gradients on M·x = b, M a nonsingular M-matrix (the graph
// Laplacian plus the absorption, positive definite) and b > 0. Stops when the true residual (not
// the recursive one) has a componentwise backward error (Oettli–Prager) ≤ tol:
// |b − M·x|_i ≤ tol·(b + |M|·x)_i, i.e. x solves exactly a system whose every entry is within a
// relative tol of ours, what a backward-stable direct solve gives with tol ~ n·eps. (M⁻¹ ≥ 0
// entrywise then bounds the error: |x − y| ≤ tol·M⁻¹(b + |M|x).) Starts from the constant
// c = Σb / Σa (a = M·1, the absorption), the Galerkin solution on the constant vector, which
// removes the slowest mode (the chain's mean absorption time).
template <class Product>
CgOutcome conjugate_gradients(const Product& product, const Eigen::VectorXd& diagonal, const Eigen::VectorXd& b,
                              const Eigen::VectorXd& absorption, double tol, int max_iterations, Eigen::VectorXd& x) {
  const Eigen::Index m = b.size();
  CgOutcome out;
  double sum_b = 0.0, sum_a = 0.0;
  for (Eigen::Index i = 0; i < m; ++i) sum_b += b[i], sum_a += absorption[i];
  x = Eigen::VectorXd::Constant(m, sum_a > 0.0 ? std::max(1.0, sum_b / sum_a) : 1.0);
  Eigen::VectorXd r(m), z(m), p(m), q(m);
  // (|M|·x)_i = M_ii·x_i + Σ_j w_ij·x_j = 2·M_ii·x_i − (M·x)_i for x ≥ 0; q holds M·x.
  auto backward_error = [&](const Eigen::VectorXd& res) {
    double worst = 0.0;
    for (Eigen::Index i = 0; i < m; ++i) {
      const double scale = b[i] + std::abs(2.0 * diagonal[i] * x[i] - q[i]);
      worst = std::max(worst, std::abs(res[i]) / scale);
    }
    return worst;
  };
  // The recursive residual's test, against b + 2·M_ii·|x_i| (≥ the bound above up to rounding).
  auto recursive_test = [&](const Eigen::VectorXd& res) {
    double worst = 0.0;
    for (Eigen::Index i = 0; i < m; ++i)
      worst = std::max(worst, std::abs(res[i]) / (b[i] + 2.0 * diagonal[i] * std::abs(x[i])));
    return worst;
  };
  product(x, q);
  r = b - q;
  int restarts = 0;
  while (true) {
    z = r.cwiseQuotient(diagonal);
    p = z;
    double rz = dot(r, z);
    for (; out.iterations < max_iterations; ++out.iterations) {
      if (recursive_test(r) <= 0.25 * tol) break;  // margin for the drift
      product(p, q);
      const double pq = dot(p, q);
      if (!(pq > 0.0) || !std::isfinite(pq)) break;
      const double alpha = rz / pq;
      x += alpha * p;
      r -= alpha * q;
      z = r.cwiseQuotient(diagonal);
      const double rz_next = dot(r, z);
      p = z + (rz_next / rz) * p;
      rz = rz_next;
    }
    // The recursive residual drifts from the true one: check the true one, restart from it (twice).
    product(x, q);
    r = b - q;
    out.residual = backward_error(r);
    out.converged = out.residual <= tol;
    if (out.converged || ++restarts > 2 || out.iterations >= max_iterations) break;
  }
  return out;
}

// ---- the dense single-precision form ---------------------------------------------------------

// s = Σ_j a_j·x_j (j < len) and y_j += a_j·xi: one row of the upper triangle, used for its row and
// (by symmetry) its column. The sum runs in 8 fixed lanes combined in a fixed order, so every
// instruction set does the same arithmetic (the AVX2 clone has no fused multiply-add).
MESHSAL_AVX2_CLONES
double row_product(const float* a, const double* x, double xi, double* y, int len) {
  double acc[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  int j = 0;
  for (; j + 8 <= len; j += 8)
    for (int l = 0; l < 8; ++l) {
      const double w = a[j + l];
      acc[l] += w * x[j + l];
      y[j + l] += w * xi;
    }
  double s = ((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7]));
  for (; j < len; ++j) {
    const double w = a[j];
    s += w * x[j];
    y[j] += w * xi;
  }
  return s;
}

// Counts the positive weights of a[0, len); false if one is negative, NaN or infinite.
MESHSAL_AVX2_CLONES
bool count_positive(const float* a, int len, int* positive) {
  int bad = 0, pos = 0;
  for (int j = 0; j < len; ++j) {
    const float v = a[j];
    bad += !(v >= 0.0f) | (v > std::numeric_limits<float>::max());
    pos += v > 0.0f;
  }
  *positive = pos;
  return bad == 0;
}

// out = W·x for the packed symmetric W, reading each stored weight once. The rows are cut into a
// fixed number of blocks of about equal weight counts (whatever the thread count); each block adds
// its rows' and columns' contributions into its own buffer, and the buffers are added in block
// order: the same sums in the same order for any thread count.
class PackedProduct {
 public:
  static constexpr int kBlocks = 16;
  explicit PackedProduct(const DenseAffinity& w) : w_(w), n_(w.size()) {
    const std::size_t ns = static_cast<std::size_t>(n_), total = ns * (ns + 1) / 2;
    std::size_t done = 0;
    int r = 0;
    start_[0] = 0;
    for (int b = 1; b < kBlocks; ++b) {
      while (r < n_ && done < total / kBlocks * static_cast<std::size_t>(b)) done += ns - static_cast<std::size_t>(r++);
      start_[b] = r;
    }
    start_[kBlocks] = n_;
    partial_.assign(static_cast<std::size_t>(kBlocks) * ns, 0.0);
  }
  /// out = W·x, or (with_diagonal false) the off-diagonal part of W times x
  void operator()(const double* x, double* out, bool with_diagonal = true) {
    const std::size_t ns = static_cast<std::size_t>(n_);
#pragma omp parallel
    {
#pragma omp for schedule(dynamic, 1)
    for (int b = 0; b < kBlocks; ++b) {
      double* y = partial_.data() + static_cast<std::size_t>(b) * ns;
      std::fill(y + start_[b], y + n_, 0.0);
      for (int i = start_[b]; i < start_[b + 1]; ++i) {
        const float* a = w_.row(i);
        const double self = with_diagonal ? static_cast<double>(a[0]) * x[i] : 0.0;
        const double own = self + row_product(a + 1, x + i + 1, x[i], y + i + 1, n_ - i - 1);
        y[i] += own;
      }
    }
#pragma omp for schedule(static)  // after the implicit barrier: every block is done
    for (int i = 0; i < n_; ++i) {
      double s = 0.0;
      for (int b = 0; b < kBlocks && start_[b] <= i; ++b) s += partial_[static_cast<std::size_t>(b) * ns + static_cast<std::size_t>(i)];
      out[i] = s;
    }
    }  // one parallel region per product: a fork and two barriers
  }

 private:
  const DenseAffinity& w_;
  int n_;
  int start_[kBlocks + 1];
  std::vector<double> partial_;
};

// Connected components of the graph of positive weights, by breadth-first search that scans only
// the nodes not reached yet: on a near-complete graph that list empties after a few nodes, so the
// cost is ~n·(a few) instead of n². Returns each node's component (numbered by lowest node).
std::vector<int> dense_components(const DenseAffinity& w, std::size_t* count) {
  const int n = w.size();
  std::vector<int> comp(static_cast<std::size_t>(n), -1), unvisited, queue;
  unvisited.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) unvisited.push_back(i);
  std::size_t c = 0;
  std::size_t head = 0;
  while (!unvisited.empty()) {
    const int s = unvisited.front();
    unvisited.erase(unvisited.begin());
    comp[s] = static_cast<int>(c);
    queue.assign(1, s);
    head = 0;
    while (head < queue.size() && !unvisited.empty()) {
      const int u = queue[head++];
      std::size_t keep = 0;
      for (int v : unvisited) {
        if (w(u, v) > 0.0f) comp[v] = static_cast<int>(c), queue.push_back(v);
        else unvisited[keep++] = v;
      }
      unvisited.resize(keep);
    }
    ++c;
  }
  *count = c;
  return comp;
}

}  // namespace

std::vector<double> absorbed_time(const AffinityGraph& g, const std::vector<int>& absorbing,
                                  MarkovSolver solver, AbsorbedTimeReport* report) {
  check_graph(g);
  const int n = g.size();
  std::vector<char> is_absorbing(static_cast<std::size_t>(n), 0);
  for (int s : absorbing) {
    if (s < 0 || s >= n)
      throw OptionError("absorbed_time: absorbing node " + std::to_string(s) + " out of range [0, " +
                        std::to_string(n) + ")");
    is_absorbing[s] = 1;
  }

  // Row sums of W and of A = W[:, absorbing]; components of the graph of positive weights.
  std::vector<double> off_sum(static_cast<std::size_t>(n), 0.0), a_sum(static_cast<std::size_t>(n), 0.0);
  std::vector<int> parent(static_cast<std::size_t>(n));
  std::iota(parent.begin(), parent.end(), 0);
  for (int i = 0; i < n; ++i)
    if (is_absorbing[i]) a_sum[i] += g.self_loop[i];
  for (const WeightedEdge& e : g.edges) {
    if (e.weight <= 0.0) continue;
    off_sum[e.i] += e.weight, off_sum[e.j] += e.weight;
    if (is_absorbing[e.j]) a_sum[e.i] += e.weight;
    if (is_absorbing[e.i]) a_sum[e.j] += e.weight;
    const int ri = find_root(parent, e.i), rj = find_root(parent, e.j);
    if (ri != rj) parent[std::max(ri, rj)] = std::min(ri, rj);
  }
  // A component reaches absorption iff one of its nodes has a positive weight to a duplicate;
  // a seed with a zero self-loop and no edges does not.
  std::vector<char> reaches(static_cast<std::size_t>(n), 0);
  std::size_t components = 0;
  for (int i = 0; i < n; ++i) {
    if (find_root(parent, i) == i) ++components;
    if (a_sum[i] > 0.0) reaches[find_root(parent, i)] = 1;
  }
  std::vector<int> index(static_cast<std::size_t>(n), -1);
  std::vector<double> diagonal, rhs;
  for (int i = 0; i < n; ++i) {
    if (!reaches[find_root(parent, i)]) continue;
    index[i] = static_cast<int>(diagonal.size());
    // (D − W)_ii = Σ_{j≠i} W_ij + a_i: summed without W_ii, so that nothing cancels.
    diagonal.push_back(off_sum[i] + a_sum[i]);
    rhs.push_back(g.self_loop[i] + off_sum[i] + a_sum[i]);
  }
  const int m = static_cast<int>(diagonal.size());

  std::vector<double> y(static_cast<std::size_t>(n), std::numeric_limits<double>::infinity());
  std::size_t nonzeros = 0;
  if (m > 0) {
    const Eigen::Map<const Eigen::VectorXd> b(rhs.data(), m);
    Eigen::VectorXd x;
    std::size_t pairs = 0;
    for (const WeightedEdge& e : g.edges) pairs += e.weight > 0.0 && index[e.i] >= 0;
    // Real meshes' descriptor graphs are 60–95 % full: a dense matrix is then both smaller than
    // the sparse one and much faster to multiply.
    const bool dense_ok = dense_enough(static_cast<std::size_t>(m), pairs);
    Eigen::MatrixXd M;  // the dense system, once assembled
    bool solved = false;
    if (solver == MarkovSolver::Auto || solver == MarkovSolver::ConjugateGradient) {
      // Conditioning: a node whose links (plus absorption) sum to a tiny fraction of its self-loop
      // stays ~b_i/M_ii steps; beyond 1e6 the iteration count grows with it and Auto goes direct.
      Eigen::VectorXd diag(m), absorption(m);
      double slowest = 1.0;
      for (int i = 0; i < n; ++i) {
        if (index[i] < 0) continue;
        diag[index[i]] = diagonal[index[i]];
        absorption[index[i]] = a_sum[i];
        slowest = std::max(slowest, rhs[index[i]] / diagonal[index[i]]);
      }
      const bool explicit_cg = solver == MarkovSolver::ConjugateGradient;
      if (explicit_cg || (dense_ok && slowest <= 1e6)) {
        const int max_iterations = explicit_cg ? std::max(100, 10 * m) : 200;
        CgOutcome cg;
        if (dense_ok) {
          M = assemble_dense(g.edges, index, diagonal, &nonzeros);
          cg = conjugate_gradients([&](const Eigen::VectorXd& v, Eigen::VectorXd& out) { dense_product(M, v, out); },
                                   diag, b, absorption, kCgTolerance, max_iterations, x);
        } else {
          const SparseMatrix S = assemble(g.edges, index, diagonal, true);
          nonzeros = static_cast<std::size_t>((S.nonZeros() + m) / 2);
          const int* outer = S.outerIndexPtr();
          const int* inner = S.innerIndexPtr();
          const double* value = S.valuePtr();
          cg = conjugate_gradients(
              [&](const Eigen::VectorXd& v, Eigen::VectorXd& out) {
                // column c = row c (symmetric): each output element by one thread, in row order
#pragma omp parallel for schedule(static)
                for (int c = 0; c < m; ++c) {
                  double acc = 0.0;
                  for (int k = outer[c]; k < outer[c + 1]; ++k) acc += value[k] * v[inner[k]];
                  out[c] = acc;
                }
              },
              diag, b, absorption, kCgTolerance, max_iterations, x);
        }
        log_info("absorbed_time: conjugate gradients, " + std::to_string(cg.iterations) +
                 " iterations, relative residual " + format_g(cg.residual));
        if (cg.converged) {
          solved = true;
        } else if (explicit_cg) {
          throw SolverError("absorbed_time: conjugate gradients did not converge (backward error " +
                            format_g(cg.residual) + " after " + std::to_string(cg.iterations) +
                            " iterations; ill-conditioned system: use the Cholesky solver)");
        } else {
          log_info("absorbed_time: conjugate gradients did not converge; using a direct solver");
        }
      }
    }
    bool fall_back = false;  // Auto: a failed dense factorisation retries with CHOLMOD
    if (!solved && solver == MarkovSolver::Auto) {
      solver = dense_ok ? MarkovSolver::Dense : MarkovSolver::Cholesky;
      fall_back = dense_ok;
    }
    if (!solved && solver == MarkovSolver::Dense) {
      if (M.size() == 0) M = assemble_dense(g.edges, index, diagonal, &nonzeros);
      Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>, Eigen::Lower> llt(M);  // in place, reads the lower triangle
      if (llt.info() == Eigen::Success) {
        x = llt.solve(b);
        solved = true;
      } else if (fall_back) {
        // A pivot lost to rounding: patches whose only links are weights near the underflow of
        // double precision (absorbed times beyond 1e16). CHOLMOD's fill-reducing order copes.
        log_info("absorbed_time: dense Cholesky lost positivity to rounding; using CHOLMOD");
        solver = MarkovSolver::Cholesky;
      } else {
        throw SolverError("absorbed_time: dense Cholesky factorisation failed (try --markov-solver cholesky)");
      }
      M.resize(0, 0);
    }
    if (!solved && solver == MarkovSolver::Cholesky) {
      const SparseMatrix S = assemble(g.edges, index, diagonal, false);
      nonzeros = static_cast<std::size_t>(S.nonZeros());
      detail::route_cholmod_messages();
      Eigen::CholmodSupernodalLLT<SparseMatrix, Eigen::Lower> llt(S);
      if (llt.info() != Eigen::Success) throw SolverError("absorbed_time: Cholesky factorisation failed");
      x = llt.solve(b);
    }
    for (int i = 0; i < n; ++i)
      if (index[i] >= 0) y[i] = std::max(1.0, x[index[i]]);  // y ≥ 1 exactly; rounding can dip
  }
  if (report) {
    report->nodes = static_cast<std::size_t>(n);
    report->absorbing = static_cast<std::size_t>(std::count(is_absorbing.begin(), is_absorbing.end(), 1));
    report->components = components;
    report->unreachable = static_cast<std::size_t>(n - m);
    report->nonzeros = nonzeros;
  }
  return y;
}

bool dense_enough(std::size_t nodes, std::size_t pairs) {
  return nodes <= static_cast<std::size_t>(kMaxDenseNodes) && (nodes + pairs) * 16 >= nodes * (nodes + 1) / 2;
}

DenseAffinity::DenseAffinity(int n) : n_(n) {
  if (n < 0) throw OptionError("DenseAffinity: negative size");
  const std::size_t count = static_cast<std::size_t>(n) * (static_cast<std::size_t>(n) + 1) / 2;
  const std::size_t bytes = std::max<std::size_t>(count * sizeof(float), 1);
  void* p = nullptr;
#ifdef __linux__
  constexpr std::size_t huge = std::size_t(2) << 20;
  if (bytes >= huge) {
    p = std::aligned_alloc(huge, (bytes + huge - 1) / huge * huge);
    if (p) madvise(p, bytes, MADV_HUGEPAGE);  // a hint: without it, ordinary pages
  }
#endif
  if (!p) p = std::malloc(bytes);
  if (!p) throw std::bad_alloc();
  data_.reset(static_cast<float*>(p));
  std::memset(p, 0, count * sizeof(float));
}

void DenseAffinity::Free::operator()(float* p) const noexcept { std::free(p); }

std::vector<double> absorbed_time(const DenseAffinity& w, const std::vector<int>& absorbing,
                                  AbsorbedTimeReport* report) {
  const int n = w.size();
  const std::size_t ns = static_cast<std::size_t>(n);
  std::size_t nonzeros = 0;
  for (int i = 0; i < n; ++i) {
    const float* a = w.row(i);
    int positive = 0;
    if (!count_positive(a, n - i, &positive))
      throw OptionError("absorbed_time: a weight of row " + std::to_string(i) + " is negative or not finite");
    nonzeros += static_cast<std::size_t>(positive - (a[0] > 0.0f));
  }
  std::vector<double> is_absorbing(ns, 0.0);
  for (int s : absorbing) {
    if (s < 0 || s >= n)
      throw OptionError("absorbed_time: absorbing node " + std::to_string(s) + " out of range [0, " +
                        std::to_string(n) + ")");
    is_absorbing[static_cast<std::size_t>(s)] = 1.0;
  }
  PackedProduct product(w);
  std::vector<double> off_sum(ns), a_sum(ns);
  product(std::vector<double>(ns, 1.0).data(), off_sum.data(), false);  // Σ_{j≠i} W_ij
  product(is_absorbing.data(), a_sum.data());                    // A·1 = W[:, absorbing]·1
  std::size_t components = 0;
  const std::vector<int> comp = dense_components(w, &components);
  std::vector<char> reaches(components, 0);
  for (int i = 0; i < n; ++i)
    if (a_sum[i] > 0.0) reaches[static_cast<std::size_t>(comp[i])] = 1;
  std::vector<int> solved;
  for (int i = 0; i < n; ++i)
    if (reaches[static_cast<std::size_t>(comp[i])]) solved.push_back(i);
  const int m = static_cast<int>(solved.size());
  if (report) {
    report->nodes = ns;
    report->absorbing = static_cast<std::size_t>(std::count(is_absorbing.begin(), is_absorbing.end(), 1.0));
    report->components = components;
    report->unreachable = ns - solved.size();
    report->nonzeros = nonzeros + solved.size();
  }
  std::vector<double> y(ns, std::numeric_limits<double>::infinity());
  if (m == 0) return y;
  if (m < n) {
    // Unreachable components share no weight with the rest: solve the rest on its own.
    DenseAffinity sub(m);
    std::vector<int> sub_absorbing;
    for (int r = 0; r < m; ++r) {
      float* out = sub.row(r);
      for (int c = r; c < m; ++c) out[c - r] = w(solved[r], solved[c]);
      if (is_absorbing[solved[r]] > 0.0) sub_absorbing.push_back(r);
    }
    const std::vector<double> ys = absorbed_time(sub, sub_absorbing, nullptr);
    for (int r = 0; r < m; ++r) y[solved[r]] = ys[r];
    return y;
  }

  // (D − W)_ii = Σ_{j≠i} W_ij + a_i, summed without W_ii so that nothing cancels; b = D·1.
  Eigen::VectorXd diag(n), rhs(n), absorption(n), self(n);  // self: W_ii
  double slowest = 1.0;
  for (int i = 0; i < n; ++i) {
    self[i] = w.row(i)[0];
    const double off = off_sum[i];
    diag[i] = off + a_sum[i];
    rhs[i] = self[i] + off + a_sum[i];
    absorption[i] = a_sum[i];
    slowest = std::max(slowest, rhs[i] / diag[i]);
  }
  bool converged = false;
  Eigen::VectorXd x;
  if (slowest <= 1e6) {
    Eigen::VectorXd wv(n);
    const CgOutcome cg = conjugate_gradients(
        [&](const Eigen::VectorXd& v, Eigen::VectorXd& out) {
          product(v.data(), wv.data(), false);
          out = diag.cwiseProduct(v) - wv;
        },
        diag, rhs, absorption, kCgTolerance, 200, x);
    log_info("absorbed_time: conjugate gradients on the packed float matrix, " + std::to_string(cg.iterations) +
             " iterations, relative residual " + format_g(cg.residual));
    converged = cg.converged;
  }
  if (!converged) {
    // Ill-conditioned (tiny weights only, e.g. a small σ²): the edge list's direct solvers on the
    // same weights (Auto there: dense LLT, CHOLMOD when that loses positivity to rounding).
    log_info("absorbed_time: the packed system is ill-conditioned; using a direct solver");
    AffinityGraph g;
    g.self_loop.resize(ns);
    for (int i = 0; i < n; ++i) {
      const float* a = w.row(i);
      g.self_loop[i] = a[0];
      for (int j = i + 1; j < n; ++j)
        if (a[j - i] > 0.0f) g.edges.push_back({i, j, a[j - i]});
    }
    return absorbed_time(g, absorbing, MarkovSolver::Auto, nullptr);
  }
  for (int i = 0; i < n; ++i) y[i] = std::max(1.0, x[i]);  // y ≥ 1 exactly; rounding can dip
  return y;
}

std::vector<double> min_max_normalised(const std::vector<double>& v) {
  std::vector<double> out(v.size(), 0.0);
  if (v.empty()) return out;
  const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
  const double range = *hi - *lo;
  if (!(range > 0.0)) return out;
  for (std::size_t i = 0; i < v.size(); ++i) out[i] = (v[i] - *lo) / range;
  return out;
}

}  // namespace meshsal
