// meshsal/markov.h: absorbing Markov chains on a weighted graph, the numerics of the saliency stage
// (paper §3.2 and §4.4). Interfaces are std::vector only; the sparse solvers stay in the .cpp.
//
// The chain: every node of a symmetric, non-negative affinity matrix W is a transient state; each
// node listed as absorbing also gets a virtual duplicate, an absorbing state, joined to the
// transient nodes by A = W[:, absorbing] (so a seed is joined to its own duplicate with weight
// W_ii). With D = diag(W·1 + A·1), Q = D⁻¹W and the fundamental matrix N = (I − Q)⁻¹, the absorbed
// time is y = N·1. N is never formed: y solves (D − W)·y = D·1, whose matrix is the graph Laplacian
// of W plus diag(A·1), symmetric positive definite on every connected component of W that holds an
// absorbing node.
#pragma once

#include <cstddef>
#include <memory>
#include <vector>

namespace meshsal {

/// One off-diagonal entry pair W_ij = W_ji of a symmetric affinity matrix.
struct WeightedEdge {
  int i = 0;            ///< node index
  int j = 0;            ///< the other node index (i != j)
  double weight = 0.0;  ///< W_ij > 0
};

/// A symmetric non-negative affinity matrix stored sparsely: its diagonal and each off-diagonal
/// pair once. Entries not listed are 0.
struct AffinityGraph {
  std::vector<double> self_loop;    ///< W_ii, one per node (the paper: 1)
  std::vector<WeightedEdge> edges;  ///< W_ij, i != j (a pair listed twice adds up)
  int size() const { return static_cast<int>(self_loop.size()); }
};

/// A symmetric non-negative affinity matrix stored densely in single precision: the upper triangle
/// row by row, row i holding W_ii, W_i,i+1, …, W_i,n−1 (n(n+1)/2 floats). The saliency stage's
/// graphs at σ² = 0.1 are 60–100 % full; this form is a quarter of a full double matrix, so the
/// matrix-vector products the solve repeats read each weight once from a few MB instead of tens.
/// Move-only; the storage is allocated in 2 MB pages where the system has them (Linux), since
/// faulting in tens of MB page by page costs more than the whole solve on virtual machines.
class DenseAffinity {
 public:
  DenseAffinity() = default;
  explicit DenseAffinity(int n);  ///< all weights 0
  int size() const { return n_; }
  float* row(int i) { return data_.get() + offset(i); }              ///< W_ii … W_i,n−1
  const float* row(int i) const { return data_.get() + offset(i); }  ///< W_ii … W_i,n−1
  float operator()(int i, int j) const { return i <= j ? row(i)[j - i] : row(j)[i - j]; }

 private:
  std::size_t offset(int i) const {
    const std::size_t k = static_cast<std::size_t>(i), m = static_cast<std::size_t>(n_);
    return k * m - k * (k - 1) / 2;  // rows 0 … i−1 hold n, n−1, …, n−i+1 weights
  }
  struct Free {
    void operator()(float* p) const noexcept;
  };
  int n_ = 0;
  std::unique_ptr<float[], Free> data_;
};

enum class MarkovSolver {
  Auto,               ///< For a system at least 1/16 full with ≤ 8000 rows (real meshes' descriptor
                      ///< graphs are 60–95 % full) whose slowest node stays ≤ 1e6 steps
                      ///< (b_i / (D − W)_ii): Jacobi-preconditioned CG on the dense matrix to a
                      ///< componentwise backward error ≤ 1e-13 (at most 200 iterations); else, or
                      ///< if CG does not get there, dense Cholesky; a dense factorisation that loses
                      ///< positivity to rounding retries with sparse Cholesky (CHOLMOD). (The
                      ///< saliency stage's Auto builds the graph as a DenseAffinity instead when it
                      ///< is at least 1/16 full: saliency.h, absorbing_passes.)
  Cholesky,           ///< sparse Cholesky (CHOLMOD supernodal); exact to rounding
  Dense,              ///< dense Cholesky (Eigen LLT); exact to rounding, n² memory
  ConjugateGradient,  ///< Jacobi-preconditioned CG (dense or sparse matrix as for Auto) to a
                      ///< componentwise backward error ≤ 1e-13, at most max(100, 10 n) iterations;
                      ///< SolverError if it does not get there (ill-conditioned: small σ²)
};

/// What a solve found.
struct AbsorbedTimeReport {
  std::size_t nodes = 0;        ///< graph nodes
  std::size_t absorbing = 0;    ///< distinct absorbing nodes
  std::size_t components = 0;   ///< connected components of W (edges with weight > 0)
  std::size_t unreachable = 0;  ///< nodes in components without an absorbing node (time = +inf)
  std::size_t nonzeros = 0;     ///< non-zeros of the lower triangle of the solved system
};

/// The rule every Auto path uses to store a symmetric system densely: at most kMaxDenseNodes rows
/// and non-zeros (the diagonal plus `pairs` off-diagonal pairs) filling at least 1/16 of the
/// n(n+1)/2 entries of a triangle. Real meshes' descriptor graphs are 60–100 % full.
constexpr int kMaxDenseNodes = 8000;  ///< a packed float triangle of 8000 rows is 128 MB
bool dense_enough(std::size_t nodes, std::size_t pairs);

/// Absorbed time y (≥ 1) of every node, as described at the top of this file. Repeated entries of
/// `absorbing` are ignored. Nodes of a connected component that holds no absorbing node are never
/// absorbed: their time is +infinity (never NaN); the rest of the system is solved without them.
/// Deterministic (the result does not depend on the thread count: parallel loops write one
/// output element per thread, dot products are serial). Throws OptionError for a node
/// index out of range, a negative or non-finite weight, or an edge with i == j; SolverError if
/// the factorisation fails (it cannot for valid input).
std::vector<double> absorbed_time(const AffinityGraph& graph, const std::vector<int>& absorbing,
                                  MarkovSolver solver = MarkovSolver::Auto,
                                  AbsorbedTimeReport* report = nullptr);

/// The same for a dense single-precision graph, solved by Jacobi-preconditioned conjugate gradients
/// on the packed matrix to a componentwise backward error ≤ 1e-13 relative to the stored weights
/// (the weights themselves are the double ones rounded to float: 6e-8 relative, below what the
/// single-precision descriptors they come from determine). Systems too ill-conditioned for that
/// (a node slower than 1e6 steps, or no convergence in 200 iterations) are solved as an edge list
/// of the same weights by MarkovSolver::Auto (dense Cholesky, CHOLMOD if that loses positivity).
/// Deterministic for any thread count: the products sum in fixed blocks.
std::vector<double> absorbed_time(const DenseAffinity& graph, const std::vector<int>& absorbing,
                                  AbsorbedTimeReport* report = nullptr);

/// Maps values linearly onto [0,1] (min → 0, max → 1). A constant vector maps to all 0.
/// Non-finite values are not allowed (callers replace them first).
std::vector<double> min_max_normalised(const std::vector<double>& values);

}  // namespace meshsal
