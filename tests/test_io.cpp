// Reading, writing and the .om contract: formats, messy meshes, bad input, round trips.
#include "helpers.h"

#include <meshsal/error.h>
#include <meshsal/export.h>
#include <meshsal/io.h>
#include <meshsal/log.h>
#include <meshsal/properties.h>

#include <dirent.h>
#include <sys/stat.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <chrono>
#include <thread>
#include <vector>

using namespace meshsal;
using namespace meshsal::test;

namespace {
std::string write_tmp(const std::string& name, const std::string& text) {
  const std::string p = temp_dir() + "/" + name;
  write_text(p, text);
  return p;
}
const char* kTwoTriangles = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n";
std::string file_bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}
}  // namespace

TEST_CASE("every input format reads to the same mesh") {
  const std::string obj = write_tmp("sq.obj", kTwoTriangles);
  const std::string off = write_tmp("sq.off", "OFF\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n");
  const std::string ply = write_tmp("sq.ply",
      "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 2\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n");
  const std::string stl = write_tmp("sq.stl",
      "solid sq\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 1 1 0\nendloop\nendfacet\n"
      "facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 1 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid sq\n");
  for (const auto& p : {obj, off, ply, stl}) {
    INFO(p);
    Mesh m;
    ReadReport rep;
    read_mesh(p, m, &rep);
    CHECK(m.n_vertices() == 4);
    CHECK(m.n_faces() == 2);
    CHECK(source_vertex_count(m) == 4);
    CHECK(rep.degenerate_dropped == 0);
  }
}

TEST_CASE("polygons are triangulated, degenerate faces dropped, isolated vertices kept in order") {
  const std::string p = write_tmp("messy.obj",
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 5 5 5\nv 2 0 0\n"
      "f 1 2 3 4\n"      // a quad: two triangles
      "f 2 6 6\n"        // a repeated vertex: dropped (by OpenMesh's reader or ours)
      "f 2 2 2\n");      // dropped
  Mesh m;
  ReadReport rep;
  read_mesh(p, m, &rep);
  CHECK(m.n_vertices() == 6);
  CHECK(m.n_faces() == 2);
  CHECK(rep.polygons_split == 1);
  // OFF passes repeated corners through: a pentagon with a repeat is a quad, a sliver is dropped
  const std::string off = write_tmp("messy.off",
      "OFF\n5 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n2 2 0\n5 0 1 1 2 3\n3 1 4 1\n");
  Mesh o;
  ReadReport orep;
  read_mesh(off, o, &orep);
  CHECK(o.n_faces() == 2);
  CHECK(orep.polygons_split == 1);
  CHECK(orep.degenerate_dropped == 1);
  CHECK(rep.isolated_vertices == 2);  // vertex 5 and 6 (the latter only in dropped faces)
  CHECK(m.point(Mesh::VertexHandle(4)) == Vec3(5, 5, 5));  // file order kept
}

TEST_CASE("non-manifold faces get their own vertices, mapped back to the file's") {
  // three triangles on the edge 0-1 (a "book" with three pages): the third cannot join
  const std::string p = write_tmp("book.obj",
      "v 0 0 0\nv 1 0 0\nv 0.5 1 0\nv 0.5 -1 0\nv 0.5 0 1\n"
      "f 1 2 3\nf 2 1 4\nf 1 2 5\n");
  Mesh m;
  ReadReport rep;
  read_mesh(p, m, &rep);
  CHECK(m.n_faces() == 3);
  CHECK(rep.nonmanifold_faces == 1);
  CHECK(m.n_vertices() == 5 + 3);
  CHECK(source_vertex_count(m) == 5);
  auto h = props::require(m, props::source_vertex, "test");
  for (int i = 0; i < 5; ++i) CHECK(m.property(h, Mesh::VertexHandle(i)) == i);
  CHECK(m.property(h, Mesh::VertexHandle(5)) == 0);
  CHECK(m.property(h, Mesh::VertexHandle(6)) == 1);
  CHECK(m.property(h, Mesh::VertexHandle(7)) == 4);
  // per-vertex exports follow the file: 5 rows
  auto hz = props::get_or_add(m, props::saliency);
  for (auto v : m.vertices()) m.property(hz, v) = float(v.idx());
  CHECK(source_values(m, props::saliency.name).size() == 5);
}

TEST_CASE("several components and boundaries read as they are") {
  Mesh a = icosphere(1), b = plane_grid(3);
  std::ostringstream obj;
  for (auto v : a.vertices()) obj << "v " << a.point(v)[0] << " " << a.point(v)[1] << " " << a.point(v)[2] << "\n";
  for (auto v : b.vertices()) obj << "v " << b.point(v)[0] + 3 << " " << b.point(v)[1] << " " << b.point(v)[2] << "\n";
  for (auto f : a.faces()) {
    obj << "f";
    for (auto v : a.fv_range(f)) obj << " " << v.idx() + 1;
    obj << "\n";
  }
  for (auto f : b.faces()) {
    obj << "f";
    for (auto v : b.fv_range(f)) obj << " " << v.idx() + 1 + a.n_vertices();
    obj << "\n";
  }
  Mesh m;
  read_mesh(write_tmp("two.obj", obj.str()), m);
  CHECK(m.n_vertices() == a.n_vertices() + b.n_vertices());
  CHECK(m.n_faces() == a.n_faces() + b.n_faces());
}

TEST_CASE("bad input is refused with a clear error") {
  Mesh m;
  auto refuses = [&](const std::string& path, const std::string& words) {
    INFO(path);
    try {
      read_mesh(path, m);
      FAIL("accepted");
    } catch (const InputError& e) {
      CHECK_THAT(e.what(), Catch::Contains(words));
      CHECK(std::string(e.what()).find('\n') == std::string::npos);  // one line
    }
  };
  refuses(write_tmp("empty.obj", ""), "empty");
  refuses(write_tmp("empty.om", ""), "empty");
  const char garbage[] = "\x7f\x01\x02garbage\xff\xfe";
  refuses(write_tmp("garbage.off", std::string(garbage, sizeof garbage - 1)), "garbage.off");
  refuses(write_tmp("garbage.om", "this is not an om file at all, no no"), "not an .om");
  refuses(write_tmp("garbage.ply", "ply\nformat nonsense\n\x01\x02"), "garbage.ply");
  refuses(write_tmp("nan.obj", "v 0 0 0\nv 1 nan 0\nv 1 1 0\nf 1 2 3\n"), "non-finite");
  refuses(write_tmp("inf.off", "OFF\n3 1 0\n0 0 0\n1 inf 0\n1 1 0\n3 0 1 2\n"), "non-finite");
  {  // binary coordinates that are NaN
    Mesh nan_mesh = plane_grid(2);
    nan_mesh.set_point(Mesh::VertexHandle(4), Vec3(std::nan(""), 0, 0));
    const std::string p = temp_dir() + "/nan.ply";
    write_ply(nan_mesh, p, PlyExport());
    refuses(p, "non-finite");
  }
  refuses(write_tmp("points.obj", "v 0 0 0\nv 1 0 0\n"), "no faces");
  refuses(write_tmp("range.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 9\n"), "vertices that do not exist");
  CHECK_THROWS_AS(read_mesh(temp_dir() + "/missing.obj", m), IOError);
  CHECK_THROWS_AS(read_mesh(write_tmp("x.xyz", "1 2 3"), m), InputError);
}

TEST_CASE("a truncated .om is refused, wherever it is cut") {
  Mesh m = icosphere(2);
  auto h = props::get_or_add(m, props::zernike);
  for (auto v : m.vertices()) m.property(h, v).assign(25, 0.5f);
  std::ostringstream os;
  write_mesh(m, os);
  const std::string bytes = os.str();
  for (double frac : {0.02, 0.1, 0.3, 0.5, 0.8, 0.95, 0.999}) {
    INFO("cut at " << frac);
    const std::string p = write_tmp("cut.om", bytes.substr(0, std::size_t(bytes.size() * frac)));
    Mesh r;
    CHECK_THROWS_AS(read_mesh(p, r), InputError);
  }
}

TEST_CASE(".om round trip of every contract property, through a file and a stream") {
  Mesh m = icosphere(2);
  auto hz = props::get_or_add(m, props::zernike);
  auto hs = props::get_or_add(m, props::segment);
  auto hp = props::get_or_add(m, props::patch);
  auto hb = props::get_or_add(m, props::saliency_background);
  auto hf = props::get_or_add(m, props::saliency_foreground);
  auto hd = props::get_or_add(m, props::seed);
  auto hm = props::get_or_add(m, props::saliency);
  for (auto v : m.vertices()) {
    const int i = v.idx();
    m.property(hz, v).assign(25, 0.f);
    for (int k = 0; k < 25; ++k) m.property(hz, v)[k] = float(i * 25 + k) * 1e-3f;
    m.property(hs, v) = i % 7, m.property(hp, v) = i % 31, m.property(hd, v) = i % 4;
    m.property(hb, v) = float(i) / 162.f, m.property(hf, v) = 1.f - float(i) / 162.f;
    m.property(hm, v) = float(i % 13) / 12.f;
  }
  store_run_record(m, RunRecord("describe").option("radius", 0.015).result("note", "q\"uote"));
  auto check = [&](const Mesh& r) {
    REQUIRE(r.n_vertices() == m.n_vertices());
    auto rz = props::require(r, props::zernike, "t");
    auto rs = props::require(r, props::segment, "t");
    auto rp = props::require(r, props::patch, "t");
    auto rb = props::require(r, props::saliency_background, "t");
    auto rf = props::require(r, props::saliency_foreground, "t");
    auto rd = props::require(r, props::seed, "t");
    auto rm = props::require(r, props::saliency, "t");
    for (auto v : m.vertices()) {
      CHECK(r.property(rz, v) == m.property(hz, v));
      CHECK(r.property(rs, v) == m.property(hs, v));
      CHECK(r.property(rp, v) == m.property(hp, v));
      CHECK(r.property(rb, v) == m.property(hb, v));
      CHECK(r.property(rf, v) == m.property(hf, v));
      CHECK(r.property(rd, v) == m.property(hd, v));
      CHECK(r.property(rm, v) == m.property(hm, v));
    }
    CHECK(run_record(r, "describe") == run_record(m, "describe"));
    CHECK(r.property(props::require(r, props::format_version, "t")) == props::kFormatVersion);
  };
  const std::string path = temp_dir() + "/all.om";
  write_mesh(m, path);
  Mesh r1;
  read_mesh(path, r1);
  check(r1);
  std::stringstream ss;
  write_mesh(m, ss);
  Mesh r2;
  read_mesh(ss, "om", r2);
  check(r2);
  // a later stage that reads, adds its own property and writes keeps everything upstream
  auto extra = props::get_or_add(r1, props::source_vertex);
  for (auto v : r1.vertices()) r1.property(extra, v) = v.idx();
  const std::string path2 = temp_dir() + "/all2.om";
  write_mesh(r1, path2);
  Mesh r3;
  read_mesh(path2, r3);
  check(r3);
}

TEST_CASE("a missing or mistyped property names the stage to run first") {
  Mesh m = icosphere(1);
  try {
    props::require(m, props::zernike, "segment");
    FAIL("no throw");
  } catch (const MissingPropertyError& e) {
    CHECK(e.property() == "meshsal.zernike");
    CHECK_THAT(e.what(), Catch::Contains("run meshsal-describe first"));
  }
  OpenMesh::VPropHandleT<float> wrong;
  m.add_property(wrong, "meshsal.segment");
  try {
    props::require(m, props::segment, "saliency");
    FAIL("no throw");
  } catch (const MissingPropertyError& e) {
    CHECK_THAT(e.what(), Catch::Contains("type"));
    CHECK_THAT(e.what(), Catch::Contains("meshsal-segment"));
  }
  CHECK_THROWS_AS(props::get_or_add(m, props::segment), InputError);
}

TEST_CASE("a file from a newer meshsal is refused") {
  Mesh m = icosphere(1);
  auto h = props::get_or_add(m, props::format_version);
  m.property(h) = props::kFormatVersion + 1;
  const std::string p = temp_dir() + "/newer.om";
  write_mesh(m, p);
  Mesh r;
  CHECK_THROWS_WITH(read_mesh(p, r), Catch::Contains("newer meshsal"));
}

TEST_CASE("outputs are written atomically and never half") {
  Mesh m = icosphere(1);
  CHECK_THROWS_AS(write_mesh(m, temp_dir() + "/no/such/dir/x.om"), IOError);
  CHECK_THROWS_AS(write_mesh(m, temp_dir() + "/x.obj"), IOError);  // properties only in .om
  const std::string dir = temp_dir() + "/atomic";
  ::mkdir(dir.c_str(), 0755);
  write_text(dir + "/out.om", "old contents");
  try {
    write_atomically(dir + "/out.om", [](std::ostream& os) {
      os << "partial";
      throw IOError("simulated failure");
    });
  } catch (const IOError&) {
  }
  CHECK(file_bytes(dir + "/out.om") == "old contents");  // the old file is untouched
  write_mesh(m, dir + "/out.om");
  int entries = 0;
  DIR* d = ::opendir(dir.c_str());
  while (auto* e = ::readdir(d)) entries += e->d_name[0] != '.' || std::string(e->d_name).size() > 2;
  ::closedir(d);
  CHECK(entries == 1);  // no temporary file left behind
  Mesh r;
  read_mesh(dir + "/out.om", r);
  CHECK(r.n_vertices() == m.n_vertices());
}

TEST_CASE("docs/om-contract.md lists every property of the contract header") {
  std::ifstream f(std::string(MESHSAL_SOURCE_DIR) + "/docs/om-contract.md");
  REQUIRE(f);
  const std::string doc((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  for (const auto& p : props::contract()) {
    INFO(p.name);
    CHECK(doc.find("`" + p.name + "`") != std::string::npos);
    CHECK(p.name.rfind("meshsal.", 0) == 0);
    CHECK(p.name[1] != ':');
  }
}

TEST_CASE("LogCapture holds its own thread's lines as they would be written, nested captures apart") {
  const LogLevel level = log_level();
  set_log_level(LogLevel::Info);
  std::vector<std::string> held, other, after, inner_lines, outer_lines;
  {
    LogCapture capture;
    log_warning("first");
    log_debug("below the level");
    log_info("second");
    // another thread's lines are not this capture's (there, a capture of its own holds them)
    std::thread t([&other] {
      LogCapture own;
      log_info("another thread's");
      other = own.release();
    });
    t.join();
    held = capture.release();
    log_info("after the release");
    after = capture.release();
    {
      LogCapture inner;
      log_warning("inner");
      inner_lines = inner.release();
    }
    log_warning("outer");
    outer_lines = capture.release();
  }
  set_log_level(level);
  CHECK(held == std::vector<std::string>{"meshsal: warning: first", "meshsal: second"});
  CHECK(other == std::vector<std::string>{"meshsal: another thread's"});
  CHECK(after == std::vector<std::string>{"meshsal: after the release"});
  CHECK(inner_lines == std::vector<std::string>{"meshsal: warning: inner"});
  CHECK(outer_lines == std::vector<std::string>{"meshsal: warning: outer"});
}

TEST_CASE("LogCapture also holds the progress lines of a loop its thread started, from the loop's other threads") {
  const LogLevel level = log_level();
  set_log_level(LogLevel::Info);
  std::vector<std::string> held;
  {
    LogCapture capture;
    {
      Progress progress("loop", 4);
      std::this_thread::sleep_for(std::chrono::milliseconds(600));  // lines only after half a second
      std::thread worker([&progress] { progress.advance(2); });   // 50 %, from a thread without a capture
      worker.join();
      progress.advance(2);
    }
    held = capture.release();
  }
  set_log_level(level);
  CHECK(held == std::vector<std::string>{"meshsal: loop: 50%", "meshsal: loop: done"});
}
