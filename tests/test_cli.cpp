// The executables as a user runs them: pipes, exit codes, clean stdout, untouched inputs.
#include "helpers.h"

#include <meshsal/export.h>
#include <meshsal/fusion.h>
#include <meshsal/io.h>
#include <meshsal/properties.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <vector>

using namespace meshsal::test;

namespace {
std::string bytes_of(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}
std::size_t count_lines(const std::string& s) {
  std::size_t n = 0;
  for (char c : s) n += c == '\n';
  return n;
}
const std::string kQuiet = " 2>/dev/null";
}  // namespace

TEST_CASE("describe writes .om to a file and to a pipe, with the same bytes") {
  const std::string in = bundled_mesh(), out = temp_dir() + "/cli_d.om";
  const std::string before = bytes_of(in);
  std::string stdout_text;
  REQUIRE(run_command(app("meshsal-describe") + " " + in + " " + out + " -v" + kQuiet, &stdout_text) == 0);
  CHECK(stdout_text.empty());  // logs go to stderr, never stdout
  CHECK(bytes_of(in) == before);  // the input is never modified
  std::string piped;
  REQUIRE(run_command(app("meshsal-describe") + " " + in + " -" + kQuiet, &piped) == 0);
  CHECK(piped == bytes_of(out));
  // a three-process pipe: file -> describe -> describe again (stdin) -> inspect (stdin)
  std::string listing;
  REQUIRE(run_command("cat " + out + " | " + app("meshsal-describe") + " - - | " + app("meshsal-inspect") + " -",
                      &listing) == 0);
  CHECK_THAT(listing, Catch::Contains("meshsal.zernike"));
  CHECK_THAT(listing, Catch::Contains("count=8000"));
  CHECK_THAT(listing, Catch::Contains("length=25"));
}

TEST_CASE("the programs run themselves again with malloc's huge pages: the same bytes, stdin kept") {
  // apps/hugepages.h: where transparent huge pages are "madvise", a program re-executes itself with
  // GLIBC_TUNABLES=glibc.malloc.hugetlb=1 (added to the user's own tunables); MESHSAL_HUGE_PAGES=0
  // turns that off. Either way the output is the same, and a pipe's bytes reach the re-executed
  // process.
  const std::string in = bundled_mesh(), out_on = temp_dir() + "/cli_hp_on.om";
  REQUIRE(run_command(app("meshsal-describe") + " " + in + " " + out_on + kQuiet) == 0);
  std::string off, piped;
  REQUIRE(run_command("MESHSAL_HUGE_PAGES=0 " + app("meshsal-describe") + " " + in + " -" + kQuiet, &off) == 0);
  CHECK(off == bytes_of(out_on));
  REQUIRE(run_command("cat " + out_on + " | GLIBC_TUNABLES=glibc.malloc.check=0 " + app("meshsal-describe") + " - -" +
                          kQuiet,
                      &piped) == 0);
  CHECK(piped == bytes_of(out_on));
}

TEST_CASE("inspect --dump prints one line per file vertex") {
  const std::string out = temp_dir() + "/cli_dump.om";
  REQUIRE(run_command(app("meshsal-describe") + " " + bundled_mesh() + " " + out + kQuiet) == 0);
  std::string dump;
  REQUIRE(run_command(app("meshsal-inspect") + " " + out + " --dump meshsal.zernike", &dump) == 0);
  CHECK(count_lines(dump) == 8000);
  std::istringstream first(dump.substr(0, dump.find('\n')));
  int values = 0;
  for (double x; first >> x;) ++values;
  CHECK(values == 25);
  std::string err;
  CHECK(run_command(app("meshsal-inspect") + " " + out + " --dump meshsal.nothing 2>&1 >/dev/null", &err) == 65);
  CHECK_THAT(err, Catch::Contains("present: meshsal.source_vertex"));
}

TEST_CASE("non-manifold input: per-vertex dumps keep the file's vertex count") {
  const std::string obj = temp_dir() + "/cli_book.obj";
  write_text(obj, "v 0 0 0\nv 1 0 0\nv 0.5 1 0\nv 0.5 -1 0\nv 0.5 0 1\nv 3 3 3\nf 1 2 3\nf 2 1 4\nf 1 2 5\n");
  const std::string out = temp_dir() + "/cli_book.om";
  REQUIRE(run_command(app("meshsal-describe") + " " + obj + " " + out + kQuiet) == 0);
  std::string dump;
  REQUIRE(run_command(app("meshsal-inspect") + " " + out + " --dump meshsal.zernike", &dump) == 0);
  CHECK(count_lines(dump) == 6);
  REQUIRE(run_command(app("meshsal-inspect") + " " + out + " --dump meshsal.zernike --all-vertices", &dump) == 0);
  CHECK(count_lines(dump) == 9);
}

TEST_CASE("exit codes and one-line errors") {
  const std::string d = app("meshsal-describe");
  std::string err;
  auto code = [&](const std::string& args) {
    return run_command(d + " " + args + " 2>&1 >/dev/null", &err);
  };
  CHECK(code(temp_dir() + "/does-not-exist.obj " + temp_dir() + "/x.om") == 74);
  CHECK(count_lines(err) == 1);
  write_text(temp_dir() + "/cli_empty.off", "");
  CHECK(code(temp_dir() + "/cli_empty.off " + temp_dir() + "/x.om") == 65);
  CHECK_THAT(err, Catch::Contains("empty"));
  write_text(temp_dir() + "/cli_garbage.obj", "\x01\x02\x03 garbage \xff\n");
  CHECK(code(temp_dir() + "/cli_garbage.obj " + temp_dir() + "/x.om") == 65);
  CHECK(count_lines(err) == 1);
  CHECK(code(bundled_mesh() + " " + temp_dir() + "/x.ply") == 64);          // describe writes .om
  CHECK(code(bundled_mesh() + " " + temp_dir() + "/x.om --grid 1") == 64);  // out of range
  CHECK(code(bundled_mesh() + " " + temp_dir() + "/x.om --no-such-flag") == 64);
  CHECK(code(bundled_mesh() + " " + temp_dir() + "/no/dir/x.om") == 74);
  CHECK(code("- " + temp_dir() + "/x.om < /dev/null") == 65);               // empty stdin
  CHECK(run_command("echo 'not om' | " + d + " - " + temp_dir() + "/x.om 2>/dev/null") == 65);
}

// (A test name must not start with "--": ctest passes it to Catch as a test spec, which then reads
// it as a flag: "--help ..." printed the help and "passed" without running.)
TEST_CASE("help: --help documents every option with its default from the library") {
  std::string help;
  REQUIRE(run_command(app("meshsal-describe") + " --help", &help) == 0);
  for (const char* s : {"--radius", "0.015", "--grid", "16", "--order", "8", "--radius-reading",
                        "--no-hit-height", "1.5", "--share-spacing", "--threads", "--quiet", "--verbose"})
    CHECK_THAT(help, Catch::Contains(s));
  // the options beyond the paper, in the all-in-one and in the stages that use them
  REQUIRE(run_command(app("meshsal") + " --help", &help) == 0);
  for (const char* s : {"--background", "lowest", "flattest", "--height-weight", "--height-prior", "--up", "--method"})
    CHECK_THAT(help, Catch::Contains(s));
  REQUIRE(run_command(app("meshsal-saliency") + " --help", &help) == 0);
  for (const char* s : {"--height-weight", "--up", "--curvature-weight"}) CHECK_THAT(help, Catch::Contains(s));
  // the fusion that makes the default map, and its training
  for (const char* tool : {"meshsal", "meshsal-smooth", "meshsal-eval"}) {
    REQUIRE(run_command(app(tool) + " --help", &help) == 0);
    for (const char* s : {"--preset", "NAME=default", "--fusion-weights", "--coarse-radius", "0.06",
                          "--coarse-max-vertices", "30000", "--coarse-samples", "3000", "--coarse-share-spacing"})
      CHECK_THAT(help, Catch::Contains(s));
  }
  CHECK_THAT(help, Catch::Contains("--train-fusion"));  // meshsal-eval's
  CHECK_THAT(help, Catch::Contains("--train-without"));
  // one flag, one meaning: no tool lists a flag twice (CLI11 lets two option groups hold the same
  // name, and the first one then takes every value)
  for (const char* tool : {"meshsal", "meshsal-eval", "meshsal-describe", "meshsal-segment", "meshsal-saliency",
                           "meshsal-smooth", "meshsal-render", "meshsal-inspect", "meshsal-simplify",
                           "meshsal-viewpoint"}) {
    INFO(tool);
    REQUIRE(run_command(app(tool) + " --help", &help) == 0);
    std::istringstream lines(help);
    std::string line;
    std::map<std::string, int> seen;
    while (std::getline(lines, line)) {
      const std::size_t b = line.find_first_not_of(' ');
      if (b == std::string::npos || line[b] != '-') continue;
      std::istringstream names(line.substr(b, line.find(' ', b) - b));
      std::string name;
      while (std::getline(names, name, ','))
        if (name.rfind("--", 0) == 0) ++seen[name.substr(0, name.find_first_of("={"))];
    }
    CHECK(seen.size() > 3);
    for (const auto& [name, count] : seen) {
      INFO(name);
      CHECK(count == 1);
    }
  }
  // render's colour is not the seeds' --background
  const std::string png = temp_dir() + "/cli_bg.png";
  CHECK(run_command(app("meshsal") + " " + bundled_mesh() + " " + temp_dir() + "/cli_bg.txt --method curvature --render " +
                    png + " --background-color black --width 64 --height 48" + kQuiet) == 0);
  CHECK(run_command(app("meshsal") + " " + bundled_mesh() + " " + temp_dir() + "/cli_bg.txt --background black" + kQuiet) == 64);
  REQUIRE(run_command(app("meshsal-smooth") + " --help", &help) == 0);
  for (const char* s : {"--height-prior", "--up"}) CHECK_THAT(help, Catch::Contains(s));
}

TEST_CASE("a height prior of 1 writes the height along --up, in the file's vertex order") {
  const std::string out = temp_dir() + "/cli_height.txt";
  REQUIRE(run_command(app("meshsal") + " " + bundled_mesh() + " " + out +
                      " --method curvature --height-prior 1 --up -z" + kQuiet) == 0);
  meshsal::Mesh m;
  meshsal::read_mesh(bundled_mesh(), m);
  double lo = 1e300, hi = -1e300;
  for (auto v : m.vertices()) lo = std::min(lo, -m.point(v)[2]), hi = std::max(hi, -m.point(v)[2]);
  std::ifstream f(out);
  double x;
  std::size_t i = 0, wrong = 0;
  while (f >> x) {
    REQUIRE(i < m.n_vertices());
    const double h = (-m.point(meshsal::Mesh::VertexHandle(int(i)))[2] - lo) / (hi - lo);
    wrong += std::abs(x - h) > 1e-6;
    ++i;
  }
  CHECK(i == m.n_vertices());
  CHECK(wrong == 0);
  // refusals: a weight outside [0,1], an unknown axis, and the prior in single-map scoring
  std::string err;
  CHECK(run_command(app("meshsal") + " " + bundled_mesh() + " " + out + " --height-prior 2 2>&1 >/dev/null", &err) == 64);
  CHECK(count_lines(err) == 1);
  CHECK(run_command(app("meshsal-smooth") + " - " + out + " --up w 2>&1 >/dev/null < /dev/null", &err) == 64);
  CHECK(run_command(app("meshsal-eval") + " " + out + " " + out + " --height-prior 0.5 2>&1 >/dev/null", &err) == 64);
  CHECK_THAT(err, Catch::Contains("--dataset"));
}

TEST_CASE("the default map is the fusion, and --preset paper writes the chain map it keeps") {
  const std::string dir = temp_dir(), fused = dir + "/cli_fused.om", paper = dir + "/cli_paper.txt";
  REQUIRE(run_command(app("meshsal") + " " + bundled_mesh() + " " + fused + kQuiet) == 0);
  REQUIRE(run_command(app("meshsal") + " " + bundled_mesh() + " " + paper + " --preset paper" + kQuiet) == 0);
  meshsal::Mesh m;
  meshsal::read_mesh(fused, m);
  CHECK_FALSE(meshsal::run_record(m, "fusion").empty());
  const std::vector<double> chain = meshsal::source_values(m, "meshsal.saliency_chain"),
                            map = meshsal::source_values(m, "meshsal.saliency");
  std::ifstream f(paper);
  double x;
  std::size_t i = 0, wrong = 0, same = 0;
  while (f >> x) {
    REQUIRE(i < chain.size());
    wrong += std::abs(x - chain[i]) > 1e-6;  // the .txt holds 9 digits
    same += std::abs(map[i] - chain[i]) < 1e-6;
    ++i;
  }
  CHECK(i == chain.size());
  CHECK(wrong == 0);
  CHECK(same < chain.size() / 10);  // the fused map is another map
  // a weights file replaces the built-in weights; a bad one is a one-line error before any work
  const std::string w = dir + "/cli_weights.txt", only_chain = dir + "/cli_chain.txt";
  write_text(w, "curvature 0\nlog_curvature 0\nchain 1\nforeground 0\ndistance 0\nrarity 0\n"
                "global_contrast 0\nlocal_contrast 0\ncoarse_distance 0\ncoarse_rarity 0\n"
                "coarse_global_contrast 0\ncoarse_local_contrast 0\n");
  REQUIRE(run_command(app("meshsal") + " " + bundled_mesh() + " " + only_chain + " --fusion-weights " + w + kQuiet) == 0);
  std::ifstream g(only_chain), p(paper);
  double a, b;
  std::size_t differ = 0;
  while (g >> a && p >> b) differ += std::abs(a - b) > 1e-6;  // the chain's map is already in [0,1]
  CHECK(differ == 0);
  write_text(w, "chain 1\n");
  std::string err;
  CHECK(run_command(app("meshsal") + " " + bundled_mesh() + " " + only_chain + " --fusion-weights " + w +
                        " 2>&1 >/dev/null", &err) == 65);
  CHECK(count_lines(err) == 1);
  CHECK_THAT(err, Catch::Contains("no weight for cue"));
}

TEST_CASE("the job overlaps its Ncut with describe: the bytes of one thread and of the piped stages") {
  // meshsal builds the Ncut's graph and runs the Ncut on a thread of its own beside describe when
  // it has more than one thread, and the fusion's geometric cues are made by whichever thread is
  // free first (job.cpp); with -j 1 everything runs in turn
  const std::string dir = temp_dir(), one = dir + "/cli_j1.om", two = dir + "/cli_j2.om",
                    kept = dir + "/cli_keep";
  REQUIRE(run_command(app("meshsal") + " " + bundled_mesh() + " " + one + " -j 1" + kQuiet) == 0);
  REQUIRE(run_command(app("meshsal") + " " + bundled_mesh() + " " + two + " -j 2 --keep " + kept + kQuiet) == 0);
  CHECK(bytes_of(one) == bytes_of(two));
  {  // the whole bunny within R: describe (~0.18 s) outlasts the Ncut (~0.11 s), whose thread then
     // makes the cues (by default describe is done first, and its own thread makes them)
    const std::string wide1 = dir + "/cli_wide1.om", wide2 = dir + "/cli_wide2.om";
    REQUIRE(run_command(app("meshsal") + " " + bundled_mesh() + " " + wide1 + " -j 1 --radius 1" + kQuiet) == 0);
    REQUIRE(run_command(app("meshsal") + " " + bundled_mesh() + " " + wide2 + " -j 2 --radius 1" + kQuiet) == 0);
    CHECK(bytes_of(wide1) == bytes_of(wide2));
  }
  const std::string piped = dir + "/cli_piped.om";
  REQUIRE(run_command(app("meshsal-describe") + " " + bundled_mesh() + " - -j 2" + kQuiet + " | " +
                      app("meshsal-segment") + " - - -j 1" + kQuiet + " | " + app("meshsal-saliency") + " - -" +
                      kQuiet + " | " + app("meshsal-smooth") + " - " + piped + kQuiet) == 0);
  meshsal::Mesh a, b, k;
  meshsal::read_mesh(two, a);
  meshsal::read_mesh(piped, b);
  for (const char* p : {"meshsal.segment", "meshsal.patch", "meshsal.saliency", "meshsal.saliency_chain"})
    CHECK(meshsal::source_values(a, p) == meshsal::source_values(b, p));
  // the stage files of --keep are those of the stages run in turn
  meshsal::read_mesh(kept + "/segment.om", k);
  CHECK(meshsal::source_values(k, "meshsal.patch") == meshsal::source_values(b, "meshsal.patch"));
}

TEST_CASE("smooth --also writes the map to more files in the run, the bytes of a run each") {
  const std::string dir = temp_dir(), chain = dir + "/cli_also_chain.om";
  REQUIRE(run_command(app("meshsal-describe") + " " + bundled_mesh() + " - " + kQuiet + " | " + app("meshsal-segment") +
                      " - - " + kQuiet + " | " + app("meshsal-saliency") + " - " + chain + kQuiet) == 0);
  const std::string txt = dir + "/cli_also.txt", ply = dir + "/cli_also.ply", om = dir + "/cli_also.om";
  REQUIRE(run_command(app("meshsal-smooth") + " " + chain + " " + txt + " --also " + ply + " --also " + om + kQuiet) == 0);
  for (const std::string& one : {txt, ply, om}) {
    INFO(one);
    const std::string alone = dir + "/cli_alone" + one.substr(one.rfind('.'));
    REQUIRE(run_command(app("meshsal-smooth") + " " + chain + " " + alone + kQuiet) == 0);
    CHECK(bytes_of(one) == bytes_of(alone));
  }
}

TEST_CASE("CHOLMOD's messages never reach stdout, where the mesh bytes go") {
  // With the paper's sigma2 the chain's factorisation fails on the gaze horse
  // (docs/evaluation.md); CHOLMOD used to print its warning with printf, into the stream.
  const std::string d = shared_data();
  const std::string horse = d + "/gaze/meshes/horse.obj";
  MESHSAL_REQUIRE_DATA(std::string(!d.empty() && std::ifstream(horse) ? horse : ""));
  std::string out;
  CHECK(run_command(app("meshsal") + " " + horse + " - --sigma2 0.006667" + kQuiet, &out) == 70);
  CHECK(out.empty());
}

TEST_CASE("numbers out of range are refused in one sentence a person would write, exit 64") {
  const std::string in = bundled_mesh(), om = temp_dir() + "/cli_range.om";
  const std::string png = temp_dir() + "/cli_range.png", txt = temp_dir() + "/cli_range.txt";
  // tool, arguments, the line on stderr
  const std::vector<std::array<std::string, 3>> cases = {
      {"meshsal-segment", om + " " + om + " --segments 0", "meshsal-segment: usage error: --segments must be at least 1"},
      {"meshsal-segment", om + " " + om + " --segments 2.5", "meshsal-segment: usage error: --segments must be a whole number, at least 1"},
      {"meshsal-segment", om + " " + om + " --eta -1", "meshsal-segment: usage error: --eta must not be negative"},
      {"meshsal-segment", om + " " + om + " --min-fragment 1.5", "meshsal-segment: usage error: --min-fragment must be between 0 and 1"},
      {"meshsal-describe", in + " " + om + " --grid 1", "meshsal-describe: usage error: --grid must be between 2 and 256"},
      {"meshsal-describe", in + " " + om + " --radius 0", "meshsal-describe: usage error: --radius must be a positive number"},
      {"meshsal-saliency", om + " " + om + " --sigma2 -0.1", "meshsal-saliency: usage error: --sigma2 must be a positive number"},
      {"meshsal-smooth", om + " " + txt + " --smooth-iterations -1", "meshsal-smooth: usage error: --smooth-iterations must be at least 0"},
      {"meshsal-smooth", om + " " + txt + " --also -", "meshsal-smooth: usage error: --also: a file name is needed (- is OUTPUT's alone)"},
      {"meshsal-smooth", om + " " + txt + " --also " + png, "meshsal-smooth: usage error: --also " + png + ": the file must end in .om, .ply or .txt"},
      {"meshsal", in + " " + txt + " --sigma2 nan", "meshsal: usage error: --sigma2 must be a positive number"},
      {"meshsal", in + " " + txt + " --lee-rings 0", "meshsal: usage error: --lee-rings must be at least 1"},
      {"meshsal", in + " " + txt + " -j -1", "meshsal: usage error: --threads must be at least 0"},
      {"meshsal", in + " " + txt + " --azimuth abc", "meshsal: usage error: --azimuth must be a number, not 'abc'"},
      {"meshsal-render", in + " " + png + " --zoom 0", "meshsal-render: usage error: --zoom must be between 0.001 and 50"},
      {"meshsal-render", in + " " + png + " --width 8", "meshsal-render: usage error: --width must be between 16 and 8192"},
      {"meshsal-render", in + " " + png + " --range 1 0", "meshsal-render: usage error: --range must be LO HI with LO below HI"},
      {"meshsal-eval", txt + " " + txt + " --positive-fraction 2", "meshsal-eval: usage error: --positive-fraction must be between 0 and 1"},
      {"meshsal-eval", txt + " " + txt + " --train-without spread_curvature", "meshsal-eval: usage error: --train-without goes with --train-fusion"},
      {"meshsal-eval", txt + " " + txt + " --choose-cue-ridge 14,42", "meshsal-eval: usage error: --choose-cue-ridge goes with --train-fusion"},
      {"meshsal-eval", txt + " " + txt + " --inner-folds 1", "meshsal-eval: usage error: --inner-folds must be at least 2"},
  };
  for (const auto& [tool, args, line] : cases) {
    INFO(tool + " " + args);
    std::string err;
    CHECK(run_command(app(tool) + " " + args + " 2>&1 >/dev/null", &err) == 64);
    CHECK(err == line + "\n");
  }
}

TEST_CASE("no help or refusal shows CLI11's raw range text") {
  std::string all;
  int probed = 0;
  for (const char* tool : {"meshsal", "meshsal-eval", "meshsal-describe", "meshsal-segment", "meshsal-saliency",
                           "meshsal-smooth", "meshsal-render", "meshsal-inspect", "meshsal-simplify",
                           "meshsal-viewpoint"}) {
    std::string text;
    REQUIRE(run_command(app(tool) + " --help 2>&1", &text) == 0);
    all += text;
    // every numeric flag of the tool with a value below or above any range (the input does not
    // exist: a value that is accepted only leads to a quick I/O error)
    std::istringstream lines(text);
    std::string line;
    while (std::getline(lines, line)) {
      const std::size_t b = line.find_first_not_of(' ');
      if (b == std::string::npos || line.compare(b, 2, "--") != 0) continue;
      if (line.find(" INT") == std::string::npos && line.find(" FLOAT") == std::string::npos) continue;
      const std::string flag = line.substr(b, line.find_first_of(" =", b) - b);
      ++probed;
      for (const char* value : {"-1e9", "1e9"}) {
        std::string err;
        run_command(app(tool) + " " + temp_dir() + "/absent.obj " + temp_dir() + "/cli_raw.om " + flag + " " + value +
                        (flag == "--range" ? " 2e9" : "") + " 2>&1 >/dev/null",
                    &err);
        all += err;
      }
    }
  }
  CHECK(probed > 100);  // the numeric flags of all the tools
  CHECK(all.find("not in range") == std::string::npos);
  CHECK(all.find("1797693") == std::string::npos);
  CHECK(all.find("must be") != std::string::npos);
}

TEST_CASE("render: --range fixes the colour range, the old --range-min/--range-max spell the same") {
  const std::string om = temp_dir() + "/cli_fixed.om";
  REQUIRE(run_command(app("meshsal") + " " + bundled_mesh() + " " + om + kQuiet) == 0);
  const std::string r = app("meshsal-render") + " " + om + " ";
  const std::string common = " -p meshsal.saliency --width 160 --height 120" + kQuiet;
  const std::string d = temp_dir() + "/cli_fixed_";
  REQUIRE(run_command(r + d + "a.png --range 0 1" + common) == 0);
  REQUIRE(run_command(r + d + "b.png --range-min 0 --range-max 1" + common) == 0);
  REQUIRE(run_command(r + d + "c.png --range 0.2 0.8" + common) == 0);
  CHECK(bytes_of(d + "a.png") == bytes_of(d + "b.png"));
  CHECK(bytes_of(d + "a.png") != bytes_of(d + "c.png"));
  // -v says which range was used (whether robust clips depends on the map: test_render checks it)
  std::string err;
  const std::string verbose = " -p meshsal.saliency --width 160 --height 120 -v 2>&1 >/dev/null";
  REQUIRE(run_command(r + d + "robust.png" + verbose, &err) == 0);
  CHECK_THAT(err, Catch::Contains("colour range [") && Catch::Contains("(robust"));
  REQUIRE(run_command(r + d + "full.png --range-mode full" + verbose, &err) == 0);
  CHECK_THAT(err, Catch::Contains("(full)"));
  REQUIRE(run_command(r + d + "c.png --range 0.2 0.8" + verbose, &err) == 0);
  CHECK_THAT(err, Catch::Contains("colour range [0.2, 0.8] (fixed"));
  CHECK(run_command(r + d + "x.png --range 0 1 --range-mode full" + common + " 2>&1", &err) == 64);
  CHECK(run_command(r + d + "x.png --range-mode fixed" + common + " 2>&1", &err) == 64);
}

TEST_CASE("the gaze preset is the fusion with the gaze weights, another map than the default") {
  const std::string dir = temp_dir(), gaze = dir + "/cli_gaze.txt", def = dir + "/cli_default.txt",
                    file = dir + "/cli_gaze_file.txt", w = dir + "/cli_gaze_weights.txt";
  meshsal::write_fusion_weights(meshsal::gaze_fusion_weights(), w);
  REQUIRE(run_command(app("meshsal") + " " + bundled_mesh() + " " + gaze + " --preset gaze" + kQuiet) == 0);
  REQUIRE(run_command(app("meshsal") + " " + bundled_mesh() + " " + def + kQuiet) == 0);
  REQUIRE(run_command(app("meshsal") + " " + bundled_mesh() + " " + file + " --fusion-weights " + w + kQuiet) == 0);
  std::ifstream g(gaze), d(def), f(file);
  double a, b, c;
  std::size_t n = 0, differ = 0, same_as_file = 0;
  while (g >> a && d >> b && f >> c) ++n, differ += std::abs(a - b) > 1e-6, same_as_file += std::abs(a - c) <= 1e-9;
  CHECK(n > 1000);
  CHECK(same_as_file == n);
  CHECK(differ > n / 2);
}
