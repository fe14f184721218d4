#include <meshsal/error.h>
#include <meshsal/geometry.h>
#include <meshsal/log.h>
#include <meshsal/properties.h>
#include <meshsal/smooth.h>
#include <meshsal/validate.h>

#include "cholmod_messages.h"

#include <Eigen/CholmodSupport>
#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCore>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

namespace meshsal {

namespace {

// Each vertex's neighbours sorted by index, with a per-edge value (CSR; the values only when the
// caller gives halfedge weights). Sorting makes every sum over a 1-ring independent of OpenMesh's
// halfedge layout, so a mesh read back from `.om` smooths to the same bits as the one in memory.
struct Neighbours {
  std::vector<int> start, vertex;
  std::vector<double> weight;
};

// Each vertex's outgoing halfedges as (target, weight) sorted, from the halfedge array: halfedge
// h goes from to_vertex(h ^ 1) (its opposite) to to_vertex(h), so counting then scattering the
// halfedges by source gives every vertex its own, without circulating around each vertex. A mesh
// with status flags may hold deleted elements in its arrays: it circulates instead, over the
// same halfedges of the vertices that are left.
Neighbours neighbours(const Mesh& mesh, const std::vector<double>* halfedge_weight) {
  Neighbours nb;
  const int nv = static_cast<int>(mesh.n_vertices());
  nb.start.assign(static_cast<std::size_t>(nv) + 1, 0);
  const bool circulate =
      mesh.has_vertex_status() || mesh.has_edge_status() || mesh.has_face_status() || mesh.has_halfedge_status();
  std::vector<int> to, outgoing;  // without circulating: to_vertex of each halfedge; the rows' halfedges
  if (circulate) {
    for (auto v : mesh.vertices()) nb.start[v.idx() + 1] = static_cast<int>(mesh.valence(v));
  } else {
    const int nh = static_cast<int>(mesh.n_halfedges());
    to.resize(static_cast<std::size_t>(nh));
#pragma omp parallel for schedule(static, 4096)
    for (int h = 0; h < nh; ++h) to[static_cast<std::size_t>(h)] = mesh.to_vertex_handle(Mesh::HalfedgeHandle(h)).idx();
    for (int h = 0; h < nh; ++h) ++nb.start[static_cast<std::size_t>(to[static_cast<std::size_t>(h ^ 1)]) + 1];
  }
  for (int i = 0; i < nv; ++i) nb.start[i + 1] += nb.start[i];
  if (!circulate) {
    outgoing.resize(to.size());
    std::vector<int> fill(nb.start.begin(), nb.start.end() - 1);
    for (std::size_t h = 0; h < to.size(); ++h) outgoing[static_cast<std::size_t>(fill[static_cast<std::size_t>(to[h ^ 1])]++)] = static_cast<int>(h);
  }
  nb.vertex.resize(static_cast<std::size_t>(nb.start[nv]));
  if (halfedge_weight) nb.weight.resize(nb.vertex.size());  // the explicit rule needs none
  // each vertex fills its own rows: the same CSR for any thread count
#pragma omp parallel
  {
    std::vector<std::pair<int, double>> ring;
    auto add = [&](int h) {
      // the edge's weight: both halfedges' contributions (a sum of two is order independent)
      const double w = halfedge_weight ? (*halfedge_weight)[static_cast<std::size_t>(h)] +
                                             (*halfedge_weight)[static_cast<std::size_t>(h ^ 1)]
                                       : 1.0;
      ring.emplace_back(circulate ? mesh.to_vertex_handle(Mesh::HalfedgeHandle(h)).idx() : to[static_cast<std::size_t>(h)], w);
    };
#pragma omp for schedule(static, 4096)
    for (int i = 0; i < nv; ++i) {
      ring.clear();
      if (circulate)
        for (auto h : mesh.voh_range(Mesh::VertexHandle(i))) add(h.idx());
      else
        for (int k = nb.start[i]; k < nb.start[i + 1]; ++k) add(outgoing[static_cast<std::size_t>(k)]);
      std::sort(ring.begin(), ring.end());
      for (std::size_t k = 0; k < ring.size(); ++k) {
        nb.vertex[nb.start[i] + k] = ring[k].first;
        if (halfedge_weight) nb.weight[nb.start[i] + k] = ring[k].second;
      }
    }
  }
  return nb;
}

// `iterations` averaging steps over the CSR rows start/vertex (s <- D^-1 (Adj + I) s): each row's
// sum from its own value, then its neighbours in CSR order.
void average_steps(const std::vector<int>& start, const std::vector<int>& vertex, std::vector<double>& s,
                   int iterations) {
  const int nv = static_cast<int>(s.size());
  std::vector<double> next(s.size());
  for (int it = 0; it < iterations; ++it) {
#pragma omp parallel for schedule(static)
    for (int i = 0; i < nv; ++i) {
      double sum = s[i];
      for (int k = start[i]; k < start[i + 1]; ++k) sum += s[vertex[k]];
      next[i] = sum / (1 + start[i + 1] - start[i]);
    }
    s.swap(next);
  }
}

// The vertices in breadth-first order over the CSR (from each unvisited vertex in index order,
// neighbours in CSR order): new index -> vertex. Neighbours end up a front's width apart, so the
// values a step reads stay in cache; a subdivided mesh stores them a level apart.
std::vector<int> breadth_first_order(const std::vector<int>& start, const std::vector<int>& vertex) {
  const int nv = static_cast<int>(start.size()) - 1;
  std::vector<int> order;
  order.reserve(static_cast<std::size_t>(nv));
  std::vector<char> seen(static_cast<std::size_t>(nv), 0);
  for (int root = 0; root < nv; ++root) {
    if (seen[root]) continue;
    seen[root] = 1;
    std::size_t head = order.size();
    order.push_back(root);
    for (; head < order.size(); ++head) {
      const int v = order[head];
      for (int k = start[v]; k < start[v + 1]; ++k)
        if (!seen[vertex[k]]) seen[vertex[k]] = 1, order.push_back(vertex[k]);
    }
  }
  return order;
}

double clamped_cot(const Vec3& a, const Vec3& b) {
  constexpr double bound = 19.1;  // cot(3°)
  const double c = OpenMesh::cross(a, b).norm();
  const double cot = OpenMesh::dot(a, b) / std::max(c, std::numeric_limits<double>::min());
  return std::clamp(cot, -bound, bound);
}

void implicit_smoothing(const Mesh& mesh, std::vector<double>& s, double t, SmoothSolver solver) {
  const int nv = static_cast<int>(mesh.n_vertices());
  // Half cotangent of the angle opposite each halfedge, and a third of each face's area.
  std::vector<double> half_cot(mesh.n_halfedges(), 0.0), face_third(mesh.n_faces(), 0.0);
  for (auto f : mesh.faces()) {
    for (auto h : mesh.fh_range(f)) {
      const Vec3 p0 = mesh.point(h.from()), p1 = mesh.point(h.to()), opposite = mesh.point(h.next().to());
      half_cot[h.idx()] = 0.5 * clamped_cot(p0 - opposite, p1 - opposite);
    }
    face_third[f.idx()] = face_area_normal(mesh, f).norm() / 6.0;
  }
  Neighbours nb = neighbours(mesh, &half_cot);
  for (double& w : nb.weight) w = std::max(w, 0.0);

  std::vector<double> mass(static_cast<std::size_t>(nv), 0.0);
  std::vector<std::pair<int, double>> areas;
  double total_mass = 0.0;
  for (auto v : mesh.vertices()) {
    areas.clear();
    for (auto f : mesh.vf_range(v)) areas.emplace_back(f.idx(), face_third[f.idx()]);
    std::sort(areas.begin(), areas.end());
    for (const auto& a : areas) mass[v.idx()] += a.second;
    total_mass += mass[v.idx()];
  }
  // Vertices whose faces all have zero area get a tiny mass, so that the system stays regular.
  const double floor_mass = nv > 0 && total_mass > 0.0 ? 1e-12 * total_mass / nv : 1.0;
  for (double& m : mass) m = std::max(m, floor_mass);

  using SparseMatrix = Eigen::SparseMatrix<double, Eigen::RowMajor, int>;
  SparseMatrix A(nv, nv);  // M + t·L, full, rows sorted: built in CSR directly
  A.resizeNonZeros(nb.start[nv] + nv);
  int* outer = A.outerIndexPtr();
  int* inner = A.innerIndexPtr();
  double* value = A.valuePtr();
  int k = 0;
  Eigen::VectorXd b(nv);
  for (int i = 0; i < nv; ++i) {
    outer[i] = k;
    double diagonal = mass[i];
    bool placed = false;
    int diagonal_slot = -1;
    for (int e = nb.start[i]; e < nb.start[i + 1]; ++e) {
      if (!placed && nb.vertex[e] > i) diagonal_slot = k++, placed = true;
      inner[k] = nb.vertex[e], value[k++] = -t * nb.weight[e];
      diagonal += t * nb.weight[e];
    }
    if (!placed) diagonal_slot = k++;
    inner[diagonal_slot] = i, value[diagonal_slot] = diagonal;
    b[i] = mass[i] * s[i];
  }
  outer[nv] = k;

  Eigen::VectorXd x;
  if (solver == SmoothSolver::Cholesky) {
    const Eigen::SparseMatrix<double> lower = Eigen::SparseMatrix<double>(A).triangularView<Eigen::Lower>();
    detail::route_cholmod_messages();
    Eigen::CholmodSupernodalLLT<Eigen::SparseMatrix<double>, Eigen::Lower> llt(lower);
    if (llt.info() != Eigen::Success) throw SolverError("smooth: Cholesky factorisation of M + tL failed");
    x = llt.solve(b);
  } else {
    Eigen::ConjugateGradient<SparseMatrix, Eigen::Lower | Eigen::Upper, Eigen::DiagonalPreconditioner<double>> cg;
    cg.setTolerance(1e-10);
    cg.setMaxIterations(std::max(1000, nv));
    cg.compute(A);
    Eigen::Map<const Eigen::VectorXd> s0(s.data(), nv);
    x = cg.solveWithGuess(b, s0);
    if (cg.info() != Eigen::Success && !(cg.error() < 1e-8))
      throw SolverError("smooth: conjugate gradients did not converge on M + tL");
  }
  for (int i = 0; i < nv; ++i) s[i] = x[i];
}

}  // namespace

void explicit_smoothing(const Mesh& mesh, std::vector<double>& s, int iterations) {
  if (iterations <= 0) return;
  const Neighbours nb = neighbours(mesh, nullptr);
  const int nv = static_cast<int>(mesh.n_vertices());
  // Large meshes take the steps renumbered breadth first (the renumbering costs about two steps):
  // every row sums the same values in the same order, so the bits are those of the mesh's order.
  constexpr int kRenumberVertices = 65536, kRenumberSteps = 8;
  if (nv < kRenumberVertices || iterations < kRenumberSteps) {
    average_steps(nb.start, nb.vertex, s, iterations);
    return;
  }
  const std::vector<int> order = breadth_first_order(nb.start, nb.vertex);
  std::vector<int> rank(static_cast<std::size_t>(nv));
  for (int j = 0; j < nv; ++j) rank[order[j]] = j;
  std::vector<int> start(static_cast<std::size_t>(nv) + 1, 0), vertex(nb.vertex.size());
  for (int j = 0; j < nv; ++j) start[j + 1] = start[j] + (nb.start[order[j] + 1] - nb.start[order[j]]);
  std::vector<double> t(static_cast<std::size_t>(nv));
#pragma omp parallel for schedule(static, 4096)
  for (int j = 0; j < nv; ++j) {
    const int i = order[j];
    for (int k = nb.start[i], o = start[j]; k < nb.start[i + 1]; ++k, ++o) vertex[o] = rank[nb.vertex[k]];
    t[j] = s[i];
  }
  average_steps(start, vertex, t, iterations);
  for (int j = 0; j < nv; ++j) s[order[j]] = t[j];
}

int smoothing_iterations(double m, double spread) {
  const double k = std::ceil(spread * spread * m * 7.0 * std::sqrt(3.0) / (12.0 * M_PI));
  return static_cast<int>(std::clamp(k, 1.0, 1e6));
}

SmoothResult smooth(Mesh& mesh, const SmoothOptions& o) {
  if (!(o.spread > 0.0) || !std::isfinite(o.spread)) throw OptionError("smooth: spread must be > 0");
  if (o.iterations < 0) throw OptionError("smooth: iterations must be >= 0");
  if (!(o.time >= 0.0) || !std::isfinite(o.time)) throw OptionError("smooth: time must be >= 0");
  Timer timer;
  validate_stage_inputs(mesh, "smooth");
  const auto hf = props::require(mesh, props::saliency_foreground, "smooth");
  const auto hp = props::require(mesh, props::patch, "smooth");
  const std::size_t nv = mesh.n_vertices();

  std::vector<double> s(nv);
  std::vector<int> patch_ids;
  std::size_t in_patch = 0;
  for (auto v : mesh.vertices()) {
    s[v.idx()] = mesh.property(hf, v);  // finite (validate_stage_inputs)
    const int id = mesh.property(hp, v);
    if (id >= 0) patch_ids.push_back(id), ++in_patch;
  }
  std::sort(patch_ids.begin(), patch_ids.end());
  const std::size_t n_patches =
      static_cast<std::size_t>(std::unique(patch_ids.begin(), patch_ids.end()) - patch_ids.begin());

  SmoothResult r;
  r.mean_patch_vertices = n_patches ? double(in_patch) / double(n_patches) : 1.0;
  r.patch_radius = n_patches ? std::sqrt(surface_area(mesh) / double(n_patches) / M_PI) : 0.0;
  if (o.method == SmoothMethod::Explicit) {
    r.iterations = o.iterations > 0 ? o.iterations : smoothing_iterations(r.mean_patch_vertices, o.spread);
    explicit_smoothing(mesh, s, r.iterations);
  } else {
    r.time = o.time > 0.0 ? o.time : o.spread * o.spread * r.patch_radius * r.patch_radius / 4.0;
    if (r.time > 0.0) implicit_smoothing(mesh, s, r.time, o.solver);
  }
  if (!s.empty()) {
    const auto [lo, hi] = std::minmax_element(s.begin(), s.end());
    r.min_value = *lo, r.max_value = *hi;
  }
  const double range = r.max_value - r.min_value;
  const auto hs = props::get_or_add(mesh, props::saliency);
  for (auto v : mesh.vertices()) {
    double x = s[v.idx()];
    if (o.normalise) x = range > 0.0 ? (x - r.min_value) / range : 0.0;
    mesh.property(hs, v) = static_cast<float>(x);
  }

  RunRecord rec("smooth");
  rec.option("method", o.method == SmoothMethod::Explicit ? "explicit" : "implicit")
      .option("spread", o.spread)
      .option("iterations", o.iterations)
      .option("time", o.time)
      .option("solver", o.solver == SmoothSolver::Cholesky ? "cholesky" : "cg")
      .option("normalise", o.normalise)
      .result("mean_patch_vertices", r.mean_patch_vertices)
      .result("patch_radius", r.patch_radius)
      .result("iterations", r.iterations)
      .result("time", r.time)
      .result("min_value", r.min_value)
      .result("max_value", r.max_value);
  store_run_record(mesh, rec);
  remove_run_record(mesh, "prior");  // a new map: no prior in it (prior.h)
  remove_run_record(mesh, "fusion");  // nor a fusion (fusion.h)
  props::remove(mesh, props::saliency_chain);
  std::ostringstream msg;
  msg << "smooth: " << nv << " vertices, ";
  if (o.method == SmoothMethod::Explicit) msg << r.iterations << " averaging steps, ";
  else msg << "heat step t = " << r.time << ", ";
  msg << timer.seconds() << " s";
  log_info(msg.str());
  return r;
}

}  // namespace meshsal
