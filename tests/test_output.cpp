// Output files (DESIGN.md 5, 3.1): CSV curves, HDF5 fields + XDMF, sample files, summary.
#include <catch2/catch.hpp>

#if __has_include(<hdf5.h>)
#include <hdf5.h>
#else
#include <hdf5/serial/hdf5.h>  // Debian: io's HDF5 include directory is private to io
#endif
#include <fcntl.h>
#include <signal.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "core/model/failure.hpp"
#include "core/scene/mechanical_test.hpp"
#include "core/state/error.hpp"
#include "core/state/state.hpp"
#include "io/csv.hpp"
#include "io/fields.hpp"
#include "io/runner.hpp"
#include "io/sample_file.hpp"
#include "io/summary.hpp"
#include "support.hpp"

namespace fs = std::filesystem;
using namespace granosim;

namespace {

// f() must throw an E whose message contains `part`.
template <class E = UserError, class F>
void check_throws(F&& f, const std::string& part) {
  try {
    f();
    FAIL("no error (expected one containing: " << part << ")");
  } catch (const E& e) {
    CHECK_THAT(e.what(), Catch::Contains(part));
  }
}

// A fresh directory per test case, removed at the end.
struct TempDir {
  fs::path path;
  explicit TempDir(const std::string& tag) {
    path = fs::temp_directory_path() /
           ("granosim_test_output_" + tag + "_" + std::to_string(::getpid()));
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  std::string file(const std::string& name) const { return (path / name).string(); }
};

using granosim::test::slurp;

bool have_h5py() { return std::system("/usr/bin/python3 -c 'import h5py' 2>/dev/null") == 0; }

std::string h5check() { return std::string(GRANOSIM_SOURCE_DIR) + "/scripts/lib/h5check.py"; }

// ---- minimal HDF5 C API readers for the checks ----
struct H5 {
  hid_t id;
  herr_t (*closer)(hid_t);
  ~H5() {
    if (id >= 0) closer(id);
  }
};

std::vector<hsize_t> dims_of(hid_t file, const std::string& path) {
  H5 ds{H5Dopen2(file, path.c_str(), H5P_DEFAULT), H5Dclose};
  REQUIRE(ds.id >= 0);
  H5 sp{H5Dget_space(ds.id), H5Sclose};
  const int rank = H5Sget_simple_extent_ndims(sp.id);
  std::vector<hsize_t> d(static_cast<std::size_t>(rank));
  H5Sget_simple_extent_dims(sp.id, d.data(), nullptr);
  return d;
}

template <class T>
std::vector<T> read_all(hid_t file, const std::string& path, hid_t mem_type) {
  const auto d = dims_of(file, path);
  std::size_t n = 1;
  for (auto x : d) n *= static_cast<std::size_t>(x);
  std::vector<T> v(n);
  H5 ds{H5Dopen2(file, path.c_str(), H5P_DEFAULT), H5Dclose};
  if (n) REQUIRE(H5Dread(ds.id, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) >= 0);
  return v;
}

template <class T>
T read_attr(hid_t file, const std::string& obj, const std::string& name, hid_t mem_type) {
  H5 a{H5Aopen_by_name(file, obj.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose};
  REQUIRE(a.id >= 0);
  T v{};
  REQUIRE(H5Aread(a.id, mem_type, &v) >= 0);
  return v;
}

std::string read_attr_string(hid_t file, const std::string& obj, const std::string& name) {
  H5 a{H5Aopen_by_name(file, obj.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose};
  REQUIRE(a.id >= 0);
  H5 t{H5Tcopy(H5T_C_S1), H5Tclose};
  H5Tset_size(t.id, H5T_VARIABLE);
  H5Tset_cset(t.id, H5T_CSET_UTF8);
  char* p = nullptr;
  REQUIRE(H5Aread(a.id, t.id, &p) >= 0);
  std::string s = p;
  H5free_memory(p);
  return s;
}

// A small hand-made state: 4 elements, 3 beams.
void small_state(Elements& el, Beams& beams) {
  el.resize(4);
  for (std::size_t i = 0; i < 4; ++i) {
    const double x = static_cast<double>(i);
    el.position[i] = Vec3(x * 1e-3, 0.5e-3 * x, -x * 1e-4);
    el.velocity[i] = Vec3(0.1 * x, -0.2, 0.3 + x);
    el.orientation[i] = Quat(Eigen::AngleAxisd(0.3 * x, Vec3(1, 2, 3).normalized()));
    el.radius[i] = 0.5e-3 + 1e-5 * x;
    el.id[i] = 100 + static_cast<std::int64_t>(i);
  }
  beams.resize(3);
  for (std::size_t b = 0; b < 3; ++b) {
    beams.first[b] = static_cast<Index>(b);
    beams.second[b] = static_cast<Index>(b + 1);
    beams.intact[b] = 1;
  }
}

}  // namespace

TEST_CASE("CSV writer: header and rows round trip, flushed per row", "[output]") {
  TempDir dir("csv");
  const std::string path = dir.file("curve.csv");
  std::vector<std::vector<double>> rows = {
      {0.0, 1.0, -2.5}, {1e-9, 0.1, 1.0 / 3.0}, {2e-9, 6.02214076e23, -1e-300}};
  {
    CsvWriter w(path, {"time_s", "force_N", "depth_m"});
    w.row(rows[0]);
    w.row(rows[1]);
    // Read back while the writer is alive: rows must already be on disk.
    std::vector<std::string> cols;
    auto got = read_csv(path, cols);
    REQUIRE(cols == std::vector<std::string>{"time_s", "force_N", "depth_m"});
    REQUIRE(got.size() == 2);
    CHECK(got[1] == rows[1]);
    w.row(rows[2]);
    got = read_csv(path, cols);
    REQUIRE(got.size() == 3);
    for (std::size_t i = 0; i < rows.size(); ++i) CHECK(got[i] == rows[i]);  // bit-exact
    CHECK(w.rows_written() == 3);
    CHECK_THROWS_AS(w.row({1.0, 2.0}), InternalError);
    // A non-finite value is a blow-up the guard has not seen yet: reported as one (exit 3).
    CHECK_THROWS_AS(w.row({1.0, std::numeric_limits<double>::quiet_NaN(), 0.0}), NumericalError);
    CHECK_THROWS_AS(w.row({1.0, std::numeric_limits<double>::infinity(), 0.0}), NumericalError);
  }
  std::vector<std::string> cols;
  CHECK(read_csv(path, cols).size() == 3);  // the rejected rows wrote nothing
  CHECK(slurp(path).rfind("time_s,force_N,depth_m\n", 0) == 0);

  // Whole numbers (steps, counts) in plain digits, the rest in the shortest exact form.
  CHECK(format_double(100000.0) == "100000");
  CHECK(format_double(2e6) == "2000000");
  CHECK(format_double(-3e7) == "-30000000");
  CHECK(format_double(1e15) == "1e+15");
  CHECK(format_double(2.5e-6) == "2.5e-06");
  CHECK(format_double(0.1) == "0.1");
  CHECK(format_double(123456.5) == "123456.5");
  CHECK(std::stod(format_double(999999999999999.0)) == 999999999999999.0);

  write_csv_table(dir.file("hist.csv"), {"k", "count"}, {{0, 1}, {1, 5}, {2, 7}});
  auto hist = read_csv(dir.file("hist.csv"), cols);
  CHECK(cols == std::vector<std::string>{"k", "count"});
  CHECK(hist == std::vector<std::vector<double>>{{0, 1}, {1, 5}, {2, 7}});

  CHECK_THROWS_AS(read_csv(dir.file("missing.csv"), cols), UserError);
  CHECK_THROWS_AS(CsvWriter(dir.file("no/such/dir/c.csv"), {"a"}), UserError);
  {
    std::ofstream bad(dir.file("bad.csv"));
    bad << "a_m,b_s\n1,2\n3,x\n";
  }
  check_throws([&] { read_csv(dir.file("bad.csv"), cols); }, "bad.csv:3");
}

TEST_CASE("HDF5 fields: two snapshots read back with the C API, XDMF sidecar", "[output]") {
  TempDir dir("fields");
  Elements el;
  Beams beams;
  small_state(el, beams);
  const std::string deck = "title: test\nsample: {source: lattice}\n";
  {
    FieldWriter w(dir.path.string(), deck, 42);
    w.write(0, 0.0, el, beams, {}, {}, {});
    // Second snapshot: moved, one element critical, one beam broken.
    for (auto& p : el.position) p += Vec3(1e-6, 0, 0);
    beams.intact[1] = 0;
    std::vector<double> ms = {1e6, -2e6, 3.5e6, 0.0};
    // Element 3 critical from step 0 (a step of 0 is a step: critical).
    std::vector<std::int64_t> cs = {-1, 120, -1, 0};
    std::vector<std::int64_t> bs = {-1, 123, -1};
    w.write(123, 1.23e-6, el, beams, ms, cs, bs);
    w.write(123, 1.23e-6, el, beams, ms, cs, bs);  // same step again: ignored
    CHECK(w.snapshots() == 2);

    // Readable while the writer is still open (flushed after each snapshot).
    H5 f{H5Fopen(w.h5_path().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose};
    REQUIRE(f.id >= 0);
    CHECK(dims_of(f.id, "/snapshots/000123/position") == std::vector<hsize_t>{4, 3});

    // Beam connectivity must not change.
    Beams other = beams;
    std::swap(other.first[0], other.second[0]);
    CHECK_THROWS_AS(w.write(200, 2e-6, el, other, ms, cs, bs), InternalError);
    other = beams;
    other.first[0] = 2;  // a first end alone, and a second end alone
    CHECK_THROWS_AS(w.write(200, 2e-6, el, other, ms, cs, bs), InternalError);
    other = beams;
    other.second[2] = 0;
    CHECK_THROWS_AS(w.write(200, 2e-6, el, other, ms, cs, bs), InternalError);
    // The failure events, with criterion and mode codes that differ (rankine 2, torsion 3).
    FailureLog log;
    log.broken.push_back(BrokenBeamEvent{123, 1.23e-6, 1, 11, 12, Vec3(1e-6, 2e-6, 3e-6),
                                         CriterionKind::rankine, BreakMode::torsion, 5e7});
    w.write_events(log);
    w.close();
  }

  const std::string h5 = dir.file("fields.h5");
  H5 f{H5Fopen(h5.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose};
  REQUIRE(f.id >= 0);
  CHECK(read_attr_string(f.id, "/meta", "deck") == deck);
  CHECK(read_attr_string(f.id, "/meta", "version") == GRANOSIM_VERSION);
  CHECK(read_attr<std::uint64_t>(f.id, "/meta", "seed", H5T_NATIVE_UINT64) == 42);
  CHECK(read_attr_string(f.id, "/meta", "format") == "granosim-fields");
  CHECK(read_attr<std::int64_t>(f.id, "/meta", "format_version", H5T_NATIVE_INT64) == 1);

  CHECK(read_attr<std::int64_t>(f.id, "/snapshots/000000", "step", H5T_NATIVE_INT64) == 0);
  CHECK(read_attr<std::int64_t>(f.id, "/snapshots/000123", "step", H5T_NATIVE_INT64) == 123);
  CHECK(read_attr<double>(f.id, "/snapshots/000123", "time", H5T_NATIVE_DOUBLE) == 1.23e-6);

  const std::string s = "/snapshots/000123/";
  CHECK(dims_of(f.id, s + "position") == std::vector<hsize_t>{4, 3});
  CHECK(dims_of(f.id, s + "radius") == std::vector<hsize_t>{4});
  CHECK(dims_of(f.id, s + "velocity") == std::vector<hsize_t>{4, 3});
  CHECK(dims_of(f.id, s + "orientation") == std::vector<hsize_t>{4, 4});
  CHECK(dims_of(f.id, s + "beams") == std::vector<hsize_t>{3, 2});
  CHECK(dims_of(f.id, s + "intact") == std::vector<hsize_t>{3});

  auto pos = read_all<double>(f.id, s + "position", H5T_NATIVE_DOUBLE);
  auto pos0 = read_all<double>(f.id, "/snapshots/000000/position", H5T_NATIVE_DOUBLE);
  for (std::size_t i = 0; i < 4; ++i)
    for (int k = 0; k < 3; ++k) {
      CHECK(pos[3 * i + static_cast<std::size_t>(k)] == el.position[i][k]);
      CHECK(pos0[3 * i + static_cast<std::size_t>(k)] == el.position[i][k] - (k == 0 ? 1e-6 : 0));
    }
  auto vel = read_all<double>(f.id, s + "velocity", H5T_NATIVE_DOUBLE);
  CHECK(vel[3 * 2 + 2] == el.velocity[2].z());
  auto q = read_all<double>(f.id, s + "orientation", H5T_NATIVE_DOUBLE);
  for (std::size_t i = 0; i < 4; ++i) {
    CHECK(q[4 * i] == el.orientation[i].w());
    CHECK(q[4 * i + 1] == el.orientation[i].x());
    CHECK(q[4 * i + 3] == el.orientation[i].z());
  }
  CHECK(read_all<double>(f.id, s + "radius", H5T_NATIVE_DOUBLE) == el.radius);
  CHECK(read_all<std::int64_t>(f.id, s + "id", H5T_NATIVE_INT64) == el.id);
  CHECK(read_all<double>(f.id, s + "mean_stress", H5T_NATIVE_DOUBLE) ==
        std::vector<double>{1e6, -2e6, 3.5e6, 0.0});
  CHECK(read_all<double>(f.id, "/snapshots/000000/mean_stress", H5T_NATIVE_DOUBLE) ==
        std::vector<double>(4, 0.0));
  CHECK(read_all<std::uint8_t>(f.id, s + "critical", H5T_NATIVE_UINT8) ==
        std::vector<std::uint8_t>{0, 1, 0, 1});
  CHECK(read_all<std::int64_t>(f.id, s + "critical_step", H5T_NATIVE_INT64) ==
        std::vector<std::int64_t>{-1, 120, -1, 0});
  CHECK(read_all<std::int64_t>(f.id, "/snapshots/000000/critical_step", H5T_NATIVE_INT64) ==
        std::vector<std::int64_t>(4, -1));
  CHECK(read_all<std::int32_t>(f.id, s + "beams", H5T_NATIVE_INT32) ==
        std::vector<std::int32_t>{0, 1, 1, 2, 2, 3});
  CHECK(read_all<std::uint8_t>(f.id, s + "intact", H5T_NATIVE_UINT8) ==
        std::vector<std::uint8_t>{1, 0, 1});
  CHECK(read_all<std::uint8_t>(f.id, "/snapshots/000000/intact", H5T_NATIVE_UINT8) ==
        std::vector<std::uint8_t>{1, 1, 1});
  CHECK(read_all<std::int64_t>(f.id, s + "broken_step", H5T_NATIVE_INT64) ==
        std::vector<std::int64_t>{-1, 123, -1});

  CHECK(read_all<std::int64_t>(f.id, "/snapshots/000000/broken_step", H5T_NATIVE_INT64) ==
        std::vector<std::int64_t>(3, -1));
  CHECK(read_all<std::int32_t>(f.id, "/connectivity/vertices", H5T_NATIVE_INT32) ==
        std::vector<std::int32_t>{0, 1, 2, 3});
  CHECK(read_all<std::uint8_t>(f.id, "/events/broken/criterion", H5T_NATIVE_UINT8) ==
        std::vector<std::uint8_t>{2});
  CHECK(read_all<std::uint8_t>(f.id, "/events/broken/mode", H5T_NATIVE_UINT8) ==
        std::vector<std::uint8_t>{3});
  CHECK(read_all<std::int64_t>(f.id, "/events/broken/elements", H5T_NATIVE_INT64) ==
        std::vector<std::int64_t>{11, 12});

  // XDMF: both times, the dataset paths, both topologies.
  const std::string xmf = slurp(dir.file("fields.xmf"));
  // Every data item names an existing dataset with the dimensions given, and every attribute
  // the dataset of its own name; the topologies count the elements and the beams.
  const std::regex item("<DataItem Dimensions=\"([0-9 ]+)\"[^>]*>fields\\.h5:([^<]+)</DataItem>");
  int items = 0;
  for (auto it = std::sregex_iterator(xmf.begin(), xmf.end(), item); it != std::sregex_iterator();
       ++it, ++items) {
    std::istringstream d((*it)[1].str());
    std::vector<hsize_t> want;
    for (hsize_t v; d >> v;) want.push_back(v);
    INFO((*it)[0].str());
    CHECK(dims_of(f.id, (*it)[2].str()) == want);
  }
  CHECK(items == 2 * 12);  // per snapshot: 8 element items, 4 beam items
  const std::regex attr(
      "<Attribute Name=\"(\\w+)\"[^>]*>\\s*<DataItem[^>]*>[^<]*/(\\w+)</DataItem>");
  int attrs = 0;
  for (auto it = std::sregex_iterator(xmf.begin(), xmf.end(), attr); it != std::sregex_iterator();
       ++it, ++attrs)
    CHECK((*it)[1].str() == (*it)[2].str());
  CHECK(attrs == 2 * 8);
  CHECK_THAT(xmf, Catch::Contains("<Topology TopologyType=\"Polyvertex\" NumberOfElements=\"4\" "
                                  "NodesPerElement=\"1\">"));
  CHECK_THAT(xmf, Catch::Contains("<Topology TopologyType=\"Polyline\" NumberOfElements=\"3\" "
                                  "NodesPerElement=\"2\">"));
  CHECK_THAT(
      xmf, Catch::Contains("<Attribute Name=\"intact\" AttributeType=\"Scalar\" Center=\"Cell\">"));
  CHECK_THAT(xmf, Catch::Contains("<Attribute Name=\"broken_step\" AttributeType=\"Scalar\" "
                                  "Center=\"Cell\">"));
  CHECK_THAT(
      xmf, Catch::Contains("<Attribute Name=\"radius\" AttributeType=\"Scalar\" Center=\"Node\">"));
  CHECK_THAT(xmf, Catch::Contains("CollectionType=\"Temporal\""));
  CHECK_THAT(xmf, Catch::Contains("<Time Value=\"0\"/>"));
  CHECK_THAT(xmf, Catch::Contains("<Time Value=\"" + format_double(1.23e-6) + "\"/>"));
  CHECK_THAT(xmf, Catch::Contains("fields.h5:/snapshots/000000/position"));
  CHECK_THAT(xmf, Catch::Contains("fields.h5:/snapshots/000123/position"));
  CHECK_THAT(xmf, Catch::Contains("fields.h5:/snapshots/000123/beams"));
  CHECK_THAT(xmf, Catch::Contains("fields.h5:/snapshots/000123/intact"));
  CHECK_THAT(xmf, Catch::Contains("TopologyType=\"Polyvertex\""));
  CHECK_THAT(xmf, Catch::Contains("TopologyType=\"Polyline\""));
  CHECK_THAT(xmf, Catch::Contains("NodesPerElement=\"2\""));
  CHECK_THAT(xmf, Catch::EndsWith("</Xdmf>\n"));
  CHECK(!fs::exists(dir.file("fields.xmf.tmp")));

  if (have_h5py()) {
    const std::string cmd = "/usr/bin/python3 " + h5check() + " fields " + h5 + " 4 3 2";
    CHECK(std::system(cmd.c_str()) == 0);
  } else {
    WARN("h5py not available in /usr/bin/python3: h5py check skipped");
  }
}

TEST_CASE("HDF5 fields: large deck text, unwritable directory", "[output]") {
  TempDir dir("fields_big");
  const std::string deck(200000, 'x');  // above the 64 KiB compact attribute limit
  {
    FieldWriter w(dir.path.string(), deck, 7);
    w.close();
  }
  H5 f{H5Fopen(dir.file("fields.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose};
  REQUIRE(f.id >= 0);
  CHECK(read_attr_string(f.id, "/meta", "deck") == deck);

  fs::create_directories(dir.path / "ro");
  fs::permissions(dir.path / "ro", fs::perms::owner_read | fs::perms::owner_exec);
  if (::geteuid() != 0) {
    check_throws([&] { FieldWriter w((dir.path / "ro").string(), "", 1); },
                 "fields.h5: cannot write");
  }
  fs::permissions(dir.path / "ro", fs::perms::owner_all);
}

namespace {

Sample small_sample() {
  Sample s;
  s.shape.kind = ShapeKind::cylinder;
  s.shape.size = Vec3(1e-3, 2e-3, 3e-3);
  s.shape.radius = 0.7e-3;
  s.shape.length = 4.1e-3;
  for (int i = 0; i < 5; ++i) {
    const double x = i;
    s.position.push_back(Vec3(0.1 * x + 1.0 / 3.0, std::sqrt(2.0) * x, -x / 7.0) * 1e-3);
    s.radius.push_back((0.25 + 0.01 * x) * 1e-3);
  }
  s.bonds = {{0, 1}, {0, 2}, {1, 3}, {3, 4}};
  // The report of these datasets (a sample file's must be theirs), and a Delaunay count that
  // only the triangulation knows.
  s.report.dropped_edges = 11;
  compute_report(s);
  return s;
}

// Beam references of a stress-free sample (what a sample file must hold): each beam's chord
// and a perpendicular, seen from both ends' frames (orientation empty: identities).
std::vector<BeamRef> stress_free_refs(const Sample& s, const std::vector<Quat>& orientation) {
  std::vector<BeamRef> refs;
  for (std::size_t k = 0; k < s.bonds.size(); ++k) {
    const auto i = static_cast<std::size_t>(s.bonds[k][0]);
    const auto j = static_cast<std::size_t>(s.bonds[k][1]);
    const Quat qi = orientation.empty() ? Quat::Identity() : orientation[i];
    const Quat qj = orientation.empty() ? Quat::Identity() : orientation[j];
    const Vec3 d = s.position[j] - s.position[i];
    const Vec3 n = d.normalized();
    const double t = static_cast<double>(k);
    const Vec3 p = Eigen::AngleAxisd(0.3 + t, n) * n.unitOrthogonal();
    refs.push_back(BeamRef{d.norm(), 0.1e-3 * (1 + t), qi.conjugate() * n, qj.conjugate() * n,
                           qi.conjugate() * p, qj.conjugate() * p});
  }
  return refs;
}

// `s` saved with stress-free references (identity frames) as the file `name` in `dir`.
std::string saved_sample(const TempDir& dir, const Sample& s, const std::string& name) {
  const std::string path = dir.file(name);
  save_sample(path, s, stress_free_refs(s, {}), {}, "", 1);
  return path;
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream f(path);
  f << text;
}

void expect_user_error(const std::string& path, const std::string& fragment) {
  try {
    load_sample(path);
    FAIL("no error for " + path);
  } catch (const UserError& e) {
    CHECK_THAT(e.what(), Catch::Contains(path));
    CHECK_THAT(e.what(), Catch::Contains(fragment));
  }
}

}  // namespace

TEST_CASE("Sample file: save and load are bit-identical", "[output]") {
  TempDir dir("sample");
  const Sample s = small_sample();
  std::vector<Quat> orientation;
  for (std::size_t i = 0; i < s.size(); ++i)
    orientation.push_back(
        Quat(Eigen::AngleAxisd(0.1 + 0.2 * static_cast<double>(i), Vec3(3, -1, 2).normalized())));
  std::vector<BeamRef> refs = stress_free_refs(s, orientation);
  const std::string path = dir.file("sample.h5");
  const std::string deck = "sample:\n  source: random\n  elements: 5\n";
  save_sample(path, s, refs, orientation, deck, 0xDEADBEEFCAFEull);
  CHECK(fs::exists(path));
  CHECK(!fs::exists(path + ".tmp"));

  SampleFileInfo info;
  const Sample l = load_sample(path, info);
  CHECK(info.deck_section == deck);
  CHECK(info.seed == 0xDEADBEEFCAFEull);
  CHECK(info.version == GRANOSIM_VERSION);
  REQUIRE(l.size() == s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    CHECK(l.position[i] == s.position[i]);  // exact: == on doubles
    CHECK(l.radius[i] == s.radius[i]);
    CHECK(l.orientation[i].coeffs() == orientation[i].coeffs());
  }
  CHECK(l.bonds == s.bonds);
  REQUIRE(l.beam_refs.size() == refs.size());
  for (std::size_t k = 0; k < refs.size(); ++k) {
    CHECK(l.beam_refs[k].length0 == refs[k].length0);
    CHECK(l.beam_refs[k].radius == refs[k].radius);
    CHECK(l.beam_refs[k].dir1 == refs[k].dir1);
    CHECK(l.beam_refs[k].dir2 == refs[k].dir2);
    CHECK(l.beam_refs[k].perp1 == refs[k].perp1);
    CHECK(l.beam_refs[k].perp2 == refs[k].perp2);
  }
  CHECK(l.shape.kind == s.shape.kind);
  CHECK(l.shape.size == s.shape.size);
  CHECK(l.shape.radius == s.shape.radius);
  CHECK(l.shape.length == s.shape.length);
  const SampleReport &a = l.report, &b = s.report;
  CHECK(a.elements == b.elements);
  CHECK(a.beams == b.beams);
  CHECK(a.volume_fraction == b.volume_fraction);
  CHECK(a.cardinal_mean == b.cardinal_mean);
  CHECK(a.cardinal_min == b.cardinal_min);
  CHECK(a.cardinal_max == b.cardinal_max);
  CHECK(a.cardinal_histogram == b.cardinal_histogram);
  CHECK(a.fabric == b.fabric);
  CHECK(a.fabric_deviator == b.fabric_deviator);
  CHECK(a.radius_mean == b.radius_mean);
  CHECK(a.radius_min == b.radius_min);
  CHECK(a.radius_max == b.radius_max);
  CHECK(a.radius_std == b.radius_std);
  CHECK(a.mean_overlap == b.mean_overlap);
  CHECK(a.max_overlap == b.max_overlap);
  CHECK(a.dropped_edges == b.dropped_edges);
  CHECK(a.surface_fraction == b.surface_fraction);

  // Empty orientation list: identities are stored.
  save_sample(dir.file("id.h5"), s, stress_free_refs(s, {}), {}, deck, 1);
  const Sample li = load_sample(dir.file("id.h5"));
  for (const auto& q : li.orientation) CHECK(q.coeffs() == Quat::Identity().coeffs());

  // A save over an existing file replaces it completely.
  Sample s2 = s;
  s2.position.pop_back();
  s2.radius.pop_back();
  s2.bonds.pop_back();
  compute_report(s2);
  save_sample(path, s2, stress_free_refs(s2, {}), {}, deck, 2);
  CHECK(load_sample(path).size() == 4);

  CHECK_THROWS_AS(save_sample(dir.file("x.h5"), s, {}, {}, deck, 1), InternalError);

  if (have_h5py()) {
    const std::string cmd = "/usr/bin/python3 " + h5check() + " sample " + path + " 4 3";
    CHECK(std::system(cmd.c_str()) == 0);
  }
}

TEST_CASE("Sample file: missing or corrupt files are user errors naming the path", "[output]") {
  TempDir dir("sample_bad");
  expect_user_error(dir.file("missing.h5"), "not found");
  write_text(dir.file("text.h5"), "this is not HDF5\n");
  expect_user_error(dir.file("text.h5"), "not an HDF5 file");
  write_text(dir.file("empty.h5"), "");
  expect_user_error(dir.file("empty.h5"), "not an HDF5 file");

  // A fields file is HDF5 but not a sample.
  {
    FieldWriter w(dir.path.string(), "", 1);
    w.close();
  }
  expect_user_error(dir.file("fields.h5"), "not a granosim sample file");

  const Sample s = small_sample();
  const std::vector<BeamRef> refs = stress_free_refs(s, {});
  const std::string good = dir.file("good.h5");
  save_sample(good, s, refs, {}, "", 1);

  auto edit = [&](const std::string& name, auto&& change) {
    const std::string p = dir.file(name);
    fs::copy_file(good, p, fs::copy_options::overwrite_existing);
    H5 f{H5Fopen(p.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose};
    REQUIRE(f.id >= 0);
    change(f.id);
    return p;
  };
  // Missing dataset.
  expect_user_error(edit("nopos.h5", [](hid_t f) { H5Ldelete(f, "radius", H5P_DEFAULT); }),
                    "missing dataset 'radius'");
  expect_user_error(edit("noref.h5", [](hid_t f) { H5Ldelete(f, "beam_ref/perp2", H5P_DEFAULT); }),
                    "missing dataset 'beam_ref/perp2'");
  // The radius dataset replaced by one of `rows` values of file type `type`, written from
  // the sample's radii when given.
  const auto remake_radius = [&](hid_t f, hsize_t rows, hid_t type, bool fill) {
    H5Ldelete(f, "radius", H5P_DEFAULT);
    hsize_t d[1] = {rows};
    H5 sp{H5Screate_simple(1, d, nullptr), H5Sclose};
    H5 ds{H5Dcreate2(f, "radius", type, sp.id, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose};
    if (fill) H5Dwrite(ds.id, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, s.radius.data());
  };
  // Wrong shape: radius with 3 values for 5 elements.
  expect_user_error(edit("shape.h5", [&](hid_t f) { remake_radius(f, 3, H5T_IEEE_F64LE, false); }),
                    "dataset 'radius' has shape 3, expected 5");
  // Radii stored as 32-bit floats: refused by name (converted, they would fail the report's
  // checks with numbers that print the same).
  expect_user_error(edit("float32.h5", [&](hid_t f) { remake_radius(f, 5, H5T_IEEE_F32LE, true); }),
                    "dataset 'radius' holds 32-bit floats, expected 64-bit");
  // Bond index out of range: far out, and one past the last element (5 elements: index 5).
  for (const std::int32_t last : {99, 5}) {
    const std::string name = "bond" + std::to_string(last) + ".h5";
    expect_user_error(edit(name,
                           [last](hid_t f) {
                             H5 ds{H5Dopen2(f, "bonds", H5P_DEFAULT), H5Dclose};
                             const std::int32_t b[8] = {0, 1, 0, 2, 1, 3, 3, last};
                             H5Dwrite(ds.id, H5T_NATIVE_INT32, H5S_ALL, H5S_ALL, H5P_DEFAULT, b);
                           }),
                      "bond 3 refers to element " + std::to_string(last) + ", the sample has 5");
  }
  // A file of another format version.
  const std::int64_t two = 2;
  expect_user_error(edit("version.h5",
                         [&](hid_t f) {
                           H5 a{H5Aopen(f, "format_version", H5P_DEFAULT), H5Aclose};
                           H5Awrite(a.id, H5T_NATIVE_INT64, &two);
                         }),
                    "sample format version 2, this granosim reads version 1");
  // Contents a deck would refuse, and a report that does not describe the datasets
  // (nothing of these may reach a run: an internal error, NaN outputs or nonsense).
  const auto put = [](hid_t f, const char* name, hid_t type, const void* data) {
    H5 ds{H5Dopen2(f, name, H5P_DEFAULT), H5Dclose};
    H5Dwrite(ds.id, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
  };
  double radius[5] = {2.5e-4, -2.6e-4, 2.7e-4, 2.8e-4, 2.9e-4};
  expect_user_error(edit("rneg.h5", [&](hid_t f) { put(f, "radius", H5T_NATIVE_DOUBLE, radius); }),
                    "dataset 'radius' row 1: expected a radius > 0, found -0.00026");
  std::vector<double> pos(15, 0.0);
  for (std::size_t i = 0; i < 5; ++i)
    for (int c = 0; c < 3; ++c) pos[3 * i + static_cast<std::size_t>(c)] = s.position[i][c];
  pos[7] = std::numeric_limits<double>::quiet_NaN();
  expect_user_error(
      edit("pnan.h5", [&](hid_t f) { put(f, "position", H5T_NATIVE_DOUBLE, pos.data()); }),
      "dataset 'position' row 2: expected a finite position");
  const std::vector<double> q0(20, 0.0);
  expect_user_error(
      edit("qzero.h5", [&](hid_t f) { put(f, "orientation", H5T_NATIVE_DOUBLE, q0.data()); }),
      "dataset 'orientation' row 0: expected a unit quaternion");
  const std::int32_t dup[8] = {0, 1, 0, 2, 1, 3, 1, 0};
  expect_user_error(edit("dup.h5", [&](hid_t f) { put(f, "bonds", H5T_NATIVE_INT32, dup); }),
                    "dataset 'bonds' row 3: elements 0 and 1 are joined again (also row 0)");
  const std::int32_t self[8] = {0, 1, 0, 2, 2, 2, 3, 4};
  expect_user_error(edit("self.h5", [&](hid_t f) { put(f, "bonds", H5T_NATIVE_INT32, self); }),
                    "dataset 'bonds' row 2: expected two different elements");
  std::vector<double> l0(4);
  for (std::size_t k = 0; k < 4; ++k) l0[k] = refs[k].length0;
  l0[1] *= 1.01;
  expect_user_error(
      edit("l0.h5", [&](hid_t f) { put(f, "beam_ref/length0", H5T_NATIVE_DOUBLE, l0.data()); }),
      "group 'beam_ref' row 1: expected the reference of a stress-free beam");
  const std::int64_t six = 6;
  expect_user_error(edit("count.h5",
                         [&](hid_t f) {
                           H5 g{H5Gopen2(f, "report", H5P_DEFAULT), H5Gclose};
                           H5 a{H5Aopen(g.id, "elements", H5P_DEFAULT), H5Aclose};
                           H5Awrite(a.id, H5T_NATIVE_INT64, &six);
                         }),
                    "group 'report' describes 6 elements and 4 beams, the datasets hold 5 and 4");
  // Criteria that are not the datasets' (they would be printed and written as the sample's).
  const auto set_report_attr = [&](const std::string& name, const char* attr, hid_t type,
                                   const void* v) {
    return edit(name, [&](hid_t f) {
      H5 g{H5Gopen2(f, "report", H5P_DEFAULT), H5Gclose};
      H5 a{H5Aopen(g.id, attr, H5P_DEFAULT), H5Aclose};
      H5Awrite(a.id, type, v);
    });
  };
  const auto set_attr = [&](const std::string& name, const char* attr, double v) {
    return set_report_attr(name, attr, H5T_NATIVE_DOUBLE, &v);
  };
  expect_user_error(set_attr("cmean.h5", "cardinal_mean", 6.0),
                    "group 'report' gives cardinal_mean 6, the datasets give 1.6");
  expect_user_error(set_attr("overlap.h5", "mean_overlap", 1e-6), "gives mean_overlap 1e-06");
  expect_user_error(set_attr("phi.h5", "volume_fraction", 0.5),
                    "group 'report' gives the volume fraction 0.5");
  expect_user_error(set_attr("surface.h5", "surface_fraction", 0.5), "gives surface_fraction 0.5");
  const std::int64_t hist[3] = {0, 3, 2};
  expect_user_error(
      edit("hist.h5",
           [&](hid_t f) { put(f, "report/cardinal_histogram", H5T_NATIVE_INT64, hist); }),
      "group 'report' gives cardinal_histogram row 1 3, the datasets give 2");
  std::vector<double> fab(9, 0.0);
  expect_user_error(
      edit("fabric.h5", [&](hid_t f) { put(f, "report/fabric", H5T_NATIVE_DOUBLE, fab.data()); }),
      "group 'report' gives fabric[0][0] 0");
  // Each criterion is compared with its own formed value: these datasets have no overlaps,
  // a largest radius of 0.29 mm and a least cardinal number of 1.
  expect_user_error(set_attr("rmax.h5", "radius_max", 3e-4),
                    "gives radius_max 0.0003, the datasets give 0.00029");
  expect_user_error(set_attr("omax.h5", "max_overlap", 1e-6),
                    "gives max_overlap 1e-06, the datasets give 0");
  const std::int64_t no_beam = 0;
  expect_user_error(set_report_attr("cmin.h5", "cardinal_min", H5T_NATIVE_INT64, &no_beam),
                    "gives cardinal_min 0, the datasets give 1");
  // "To round-off" is 1e-9 relative: 1.5e-9 off is refused, 0.5e-9 off is kept (the stored
  // value, bit for bit). For the volume fraction (0.066 here) that is far below an absolute
  // 1e-9; for the cardinal number (1.6) far below 1e-3.
  const double phi = s.report.volume_fraction, cmean = s.report.cardinal_mean;
  REQUIRE(phi < 0.5);
  expect_user_error(set_attr("phi15.h5", "volume_fraction", phi * (1.0 + 1.5e-9)),
                    "group 'report' gives the volume fraction");
  CHECK(load_sample(set_attr("phi05.h5", "volume_fraction", phi * (1.0 + 0.5e-9)))
            .report.volume_fraction == phi * (1.0 + 0.5e-9));
  expect_user_error(set_attr("cmean6.h5", "cardinal_mean", cmean * (1.0 + 1e-6)),
                    "gives cardinal_mean 1.6, the datasets give 1.6");
  CHECK(load_sample(set_attr("cmean05.h5", "cardinal_mean", cmean * (1.0 + 0.5e-9)))
            .report.cardinal_mean == cmean * (1.0 + 0.5e-9));
  // A quaternion of norm 1.0001 is not a rotation (it would scale every beam's frame).
  std::vector<double> q(20, 0.0);
  for (std::size_t i = 0; i < 5; ++i) q[4 * i] = 1.0;
  q[8] = 1.0001;
  expect_user_error(
      edit("qnorm.h5", [&](hid_t f) { put(f, "orientation", H5T_NATIVE_DOUBLE, q.data()); }),
      "dataset 'orientation' row 2: expected a unit quaternion, found one of norm 1.0001");
  // Each end's saved chord and the two ends' perpendiculars must be those of the stress-free
  // beam: the second end's chord reversed, or its perpendicular reversed, is refused.
  const auto vecs = [&](const char* which) {
    std::vector<double> v(12);
    for (std::size_t k = 0; k < 4; ++k) {
      const Vec3& u = which[0] == 'd' ? refs[k].dir2 : refs[k].perp2;
      for (int c = 0; c < 3; ++c) v[3 * k + static_cast<std::size_t>(c)] = u[c];
    }
    for (int c = 0; c < 3; ++c) v[3 + static_cast<std::size_t>(c)] *= -1.0;  // row 1
    return v;
  };
  const std::vector<double> dir2 = vecs("dir2"), perp2 = vecs("perp2");
  expect_user_error(
      edit("dir2.h5", [&](hid_t f) { put(f, "beam_ref/dir2", H5T_NATIVE_DOUBLE, dir2.data()); }),
      "group 'beam_ref' row 1: expected the reference of a stress-free beam");
  expect_user_error(
      edit("perp2.h5", [&](hid_t f) { put(f, "beam_ref/perp2", H5T_NATIVE_DOUBLE, perp2.data()); }),
      "group 'beam_ref' row 1: expected the reference of a stress-free beam");
  // The shape is checked before the report: a cylinder of radius 0 is named as such (not as
  // the infinite volume fraction it would give).
  expect_user_error(edit("shape0.h5",
                         [](hid_t f) {
                           H5 g{H5Gopen2(f, "shape", H5P_DEFAULT), H5Gclose};
                           H5 a{H5Aopen(g.id, "radius", H5P_DEFAULT), H5Aclose};
                           const double zero = 0.0;
                           H5Awrite(a.id, H5T_NATIVE_DOUBLE, &zero);
                         }),
                    "attributes 'shape/radius' and 'shape/length': expected lengths > 0, found 0 "
                    "and 0.0041");
  // A negative bond index (a damaged file) is out of range too.
  expect_user_error(edit("bondneg.h5",
                         [](hid_t f) {
                           H5 ds{H5Dopen2(f, "bonds", H5P_DEFAULT), H5Dclose};
                           const std::int32_t b[8] = {0, 1, 0, 2, -1, 3, 3, 4};
                           H5Dwrite(ds.id, H5T_NATIVE_INT32, H5S_ALL, H5S_ALL, H5P_DEFAULT, b);
                         }),
                    "bond 2 refers to element -1, the sample has 5");
  // A declared size no sample can have (a damaged header): refused before any allocation.
  expect_user_error(edit("huge.h5",
                         [](hid_t f) {
                           H5Ldelete(f, "position", H5P_DEFAULT);
                           hsize_t d[2] = {1000000000000ull, 3}, chunk[2] = {1024, 3};
                           H5 sp{H5Screate_simple(2, d, nullptr), H5Sclose};
                           H5 pl{H5Pcreate(H5P_DATASET_CREATE), H5Pclose};
                           H5Pset_chunk(pl.id, 2, chunk);
                           H5 ds{H5Dcreate2(f, "position", H5T_IEEE_F64LE, sp.id, H5P_DEFAULT,
                                            pl.id, H5P_DEFAULT),
                                 H5Dclose};
                         }),
                    "dataset 'position' declares 1000000000000 rows");
  // Missing attribute.
  expect_user_error(
      edit("noattr.h5", [](hid_t f) { H5Adelete_by_name(f, "report", "beams", H5P_DEFAULT); }),
      "missing attribute 'report/beams'");
  // Truncated file.
  {
    const std::string p = dir.file("trunc.h5");
    fs::copy_file(good, p);
    fs::resize_file(p, fs::file_size(p) / 2);
    check_throws([&] { load_sample(p); }, p);
  }
}

TEST_CASE("Summary: nested YAML in insertion order, full precision", "[output]") {
  TempDir dir("summary");
  Summary s;
  s.set("title", "indentation \"quick\": test");
  s.set("results.E_M_Pa", 72.5e9);
  s.set("results.nu_M", 1.0 / 3.0);
  s.set("results.critical.load_N", 0.123456789012345678);
  s.set("results.critical.step", std::int64_t{12345});
  s.set("results.flags.cracked", true);
  s.set("performance.wall_s", 12.0);
  s.set("performance.steps", 100000);          // int → int64
  s.set("performance.beams", std::size_t{7});  // size_t → int64
  s.set("performance.dt_s", 3e-11);
  s.set("results.curve", std::vector<double>{0.1, 1e-300, -2.5});
  s.set("results.counts", std::vector<std::int64_t>{0, 7, 1234567890123});
  s.set("results.nothing", std::numeric_limits<double>::quiet_NaN());
  s.set("results.above", std::numeric_limits<double>::infinity());
  s.set("results.below", -std::numeric_limits<double>::infinity());
  s.set("results.E_M_Pa", 73e9);  // replaced in place
  CHECK(Summary{}.to_yaml() == "{}\n");  // an empty summary is still a YAML map
  CHECK_THAT(s.to_yaml(),
             Catch::Contains("  above: .inf\n") && Catch::Contains("  below: -.inf\n"));
  CHECK(s.has("results.critical.load_N"));
  CHECK(!s.has("results.critical.depth_m"));
  CHECK_THROWS_AS(s.set("title.sub", 1.0), InternalError);
  CHECK_THROWS_AS(s.set("results", 1.0), InternalError);
  CHECK_THROWS_AS(s.set("a..b", 1.0), InternalError);

  const std::string path = dir.file("summary.yaml");
  s.write(path);
  CHECK(!fs::exists(path + ".tmp"));
  const YAML::Node y = YAML::LoadFile(path);
  CHECK(y["title"].as<std::string>() == "indentation \"quick\": test");
  CHECK(y["results"]["E_M_Pa"].as<double>() == 73e9);
  CHECK(y["results"]["nu_M"].as<double>() == 1.0 / 3.0);
  CHECK(y["results"]["critical"]["load_N"].as<double>() == 0.123456789012345678);
  CHECK(y["results"]["critical"]["step"].as<std::int64_t>() == 12345);
  CHECK(y["results"]["flags"]["cracked"].as<bool>());
  CHECK(y["performance"]["wall_s"].as<double>() == 12.0);
  CHECK(y["performance"]["steps"].as<std::int64_t>() == 100000);
  CHECK(y["performance"]["beams"].as<std::int64_t>() == 7);
  CHECK(y["results"]["curve"].as<std::vector<double>>() == std::vector<double>{0.1, 1e-300, -2.5});
  CHECK(y["results"]["counts"].as<std::vector<std::int64_t>>() ==
        std::vector<std::int64_t>{0, 7, 1234567890123});
  CHECK(std::isnan(y["results"]["nothing"].as<double>()));
  CHECK(y["performance"]["dt_s"].as<double>() == 3e-11);
  // Doubles keep a point, so that YAML 1.1 readers (PyYAML) read them as floats: its float
  // needs one, "3e-11" would be a string there.
  const std::string text = slurp(path);
  CHECK_THAT(text, Catch::Contains("E_M_Pa: 73000000000.0\n"));
  CHECK_THAT(text, Catch::Contains("dt_s: 3.0e-11\n"));
  CHECK_THAT(text, Catch::Contains("1.0e-300"));
  CHECK_THAT(text, Catch::Contains("wall_s: 12.0\n"));
  CHECK_THAT(text, Catch::Contains("counts: [0, 7, 1234567890123]\n"));  // integers stay so

  // Insertion order of the top-level and nested keys.
  std::vector<std::string> top, results;
  for (const auto& kv : y) top.push_back(kv.first.as<std::string>());
  for (const auto& kv : y["results"]) results.push_back(kv.first.as<std::string>());
  CHECK(top == std::vector<std::string>{"title", "results", "performance"});
  CHECK(results == std::vector<std::string>{"E_M_Pa", "nu_M", "critical", "flags", "curve",
                                            "counts", "nothing", "above", "below"});

  CHECK_THROWS_AS(s.write(dir.file("no/such/dir/summary.yaml")), UserError);
}

// ---- audit of the output side: behaviours the tests above leave open ----

TEST_CASE("CSV writer: the header is on disk at once, batched rows after flush()", "[output]") {
  TempDir dir("csv_flush");
  const std::string path = dir.file("log.csv");
  CsvWriter w(path, {"step", "force_N", "depth_m"});
  // A run killed before its first row still leaves a CSV with its header.
  CHECK(slurp(path) == "step,force_N,depth_m\n");
  w.row({1.0, 2.0, 3.0}, false);
  w.row({2.0, 4.0, 6.0}, false);
  w.flush();  // a batch of rows (the test and failure logs): on disk after flush()
  CHECK(slurp(path) == "step,force_N,depth_m\n1,2,3\n2,4,6\n");
  // A moved writer keeps its file and its row count (the next row is row 3).
  CsvWriter moved(std::move(w));
  CHECK(moved.rows_written() == 2);
  check_throws<NumericalError>(
      [&] {
        moved.row({3.0, std::numeric_limits<double>::infinity(), 9.0});
      },
      "in column force_N of " + path + ", row 3:");
  // Column names a CSV reader would split or quote are refused.
  for (const char* bad : {"a\"b", "a,b", "", "a\nb"})
    CHECK_THROWS_AS(CsvWriter(dir.file("bad.csv"), {"ok", bad}), InternalError);
}

TEST_CASE("read_csv: a leading plus sign, short rows named", "[output]") {
  TempDir dir("csv_read");
  write_text(dir.file("plus.csv"), "a,b\n+1.5,-2\n");
  std::vector<std::string> cols;
  CHECK(read_csv(dir.file("plus.csv"), cols) == std::vector<std::vector<double>>{{1.5, -2.0}});
  write_text(dir.file("short.csv"), "a,b,c\n1,2,3\n4,5\n");
  check_throws([&] { read_csv(dir.file("short.csv"), cols); },
               "short.csv:3: 2 values, header has 3 columns");
}

TEST_CASE("Summary: strings quoted, double lists in flow style, exponents kept", "[output]") {
  TempDir dir("summary_text");
  Summary s;
  s.set("deck", "1e5");    // a YAML reader would take it unquoted as a number
  s.set("flag", "true");   // ... or as a bool
  s.set("small", 2.5e-6);  // a point already: no second one
  s.set("big", 1.5e300);
  s.set("curve", std::vector<double>{0.1, 1e-300, -2.5});
  const std::string text = s.to_yaml();
  CHECK_THAT(text, Catch::Contains("deck: \"1e5\"\n"));
  CHECK_THAT(text, Catch::Contains("flag: \"true\"\n"));
  CHECK_THAT(text, Catch::Contains("small: 2.5e-06\n"));
  CHECK_THAT(text, Catch::Contains("big: 1.5e+300\n"));
  CHECK_THAT(text, Catch::Contains("curve: [0.1, 1.0e-300, -2.5]\n"));
  const YAML::Node y = YAML::Load(text);
  CHECK(y["small"].as<double>() == 2.5e-6);
  CHECK(y["big"].as<double>() == 1.5e300);
  // A rename that fails (the path is a directory that is not empty) leaves no temporary file.
  fs::create_directories(dir.path / "taken" / "inside");
  CHECK_THROWS_AS(s.write(dir.file("taken")), UserError);
  CHECK(!fs::exists(dir.file("taken.tmp")));
  CHECK(fs::is_directory(dir.path / "taken" / "inside"));
}

TEST_CASE("HDF5 fields: XDMF types, precisions and centres, events and units", "[output]") {
  TempDir dir("fields_xmf");
  Elements el;
  Beams beams;
  small_state(el, beams);
  {
    FieldWriter w(dir.path.string(), "", 1);
    w.write(7, 7e-9, el, beams, {}, {}, {});
    // What a writer is given must match the topology it wrote: programming errors.
    Elements fewer = el;
    fewer.resize(3);
    CHECK_THROWS_AS(w.write(8, 8e-9, fewer, beams, {}, {}, {}), InternalError);
    CHECK_THROWS_AS(w.write(8, 8e-9, el, beams, {1.0, 2.0, 3.0}, {}, {}), InternalError);
    CHECK_THROWS_AS(w.write(8, 8e-9, el, beams, {}, {1, 2, 3}, {}), InternalError);
    CHECK_THROWS_AS(w.write(8, 8e-9, el, beams, {}, {}, {1, 2}), InternalError);
    CHECK(w.snapshots() == 1);
    FailureLog log;
    log.critical.push_back(CriticalElementEvent{5, 5e-9, 101, 1, Vec3(1e-6, 2e-6, 3e-6), -4e6});
    log.broken.push_back(BrokenBeamEvent{6, 6e-9, 2, 102, 103, Vec3(4e-6, 5e-6, 6e-6),
                                         CriterionKind::rankine, BreakMode::bending, 7e7});
    w.write_events(log);
    CHECK_THROWS_AS(w.write_events(log), InternalError);  // written twice
    w.close();
  }
  const std::string xmf = slurp(dir.file("fields.xmf"));
  // Each attribute: its type, centre and the number type and precision of its dataset.
  const std::string base = "fields.h5:/snapshots/000007/";
  const auto attr = [&](const std::string& name, const std::string& type, const std::string& center,
                        const std::string& dims, const std::string& number, int precision) {
    const std::string want = "<Attribute Name=\"" + name + "\" AttributeType=\"" + type +
                             "\" Center=\"" + center + "\">\n" + std::string(12, ' ') +
                             "<DataItem Dimensions=\"" + dims + "\" NumberType=\"" + number +
                             "\" Precision=\"" + std::to_string(precision) + "\" Format=\"HDF\">" +
                             base + name + "</DataItem>\n";
    INFO(name);
    CHECK_THAT(xmf, Catch::Contains(want));
  };
  attr("radius", "Scalar", "Node", "4", "Float", 8);
  attr("velocity", "Vector", "Node", "4 3", "Float", 8);
  attr("mean_stress", "Scalar", "Node", "4", "Float", 8);
  attr("critical", "Scalar", "Node", "4", "UChar", 1);
  attr("critical_step", "Scalar", "Node", "4", "Int", 8);
  attr("id", "Scalar", "Node", "4", "Int", 8);
  attr("intact", "Scalar", "Cell", "3", "UChar", 1);
  attr("broken_step", "Scalar", "Cell", "3", "Int", 8);
  CHECK_THAT(xmf, Catch::Contains("<Time Value=\"7e-09\"/>"));

  H5 f{H5Fopen(dir.file("fields.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose};
  REQUIRE(f.id >= 0);
  CHECK(read_all<std::int64_t>(f.id, "/events/critical/step", H5T_NATIVE_INT64) ==
        std::vector<std::int64_t>{5});
  CHECK(read_all<double>(f.id, "/events/critical/time", H5T_NATIVE_DOUBLE) ==
        std::vector<double>{5e-9});
  CHECK(read_all<std::int64_t>(f.id, "/events/critical/element", H5T_NATIVE_INT64) ==
        std::vector<std::int64_t>{101});
  CHECK(read_all<std::int64_t>(f.id, "/events/broken/step", H5T_NATIVE_INT64) ==
        std::vector<std::int64_t>{6});
  CHECK(read_all<double>(f.id, "/events/broken/time", H5T_NATIVE_DOUBLE) ==
        std::vector<double>{6e-9});
  CHECK(read_all<std::int64_t>(f.id, "/events/broken/beam", H5T_NATIVE_INT64) ==
        std::vector<std::int64_t>{2});
  CHECK(read_all<double>(f.id, "/events/broken/stress", H5T_NATIVE_DOUBLE) ==
        std::vector<double>{7e7});
  // Every floating-point dataset says its units.
  const std::pair<const char*, const char*> units[] = {{"/snapshots/000007/position", "m"},
                                                       {"/snapshots/000007/radius", "m"},
                                                       {"/snapshots/000007/velocity", "m/s"},
                                                       {"/snapshots/000007/orientation", "1"},
                                                       {"/snapshots/000007/mean_stress", "Pa"},
                                                       {"/events/critical/time", "s"},
                                                       {"/events/critical/position", "m"},
                                                       {"/events/critical/mean_stress", "Pa"},
                                                       {"/events/broken/time", "s"},
                                                       {"/events/broken/midpoint", "m"},
                                                       {"/events/broken/stress", "Pa"}};
  for (const auto& [ds, u] : units) {
    INFO(ds);
    CHECK(read_attr_string(f.id, ds, "units") == u);
  }
}

TEST_CASE("HDF5 fields: a state without beams has no beam grid in the XDMF", "[output]") {
  TempDir dir("fields_nobeams");
  Elements el;
  Beams beams;
  small_state(el, beams);
  beams.resize(0);
  {
    FieldWriter w(dir.path.string(), "", 1);
    w.write(0, 0.0, el, beams, {}, {}, {});
    w.close();
  }
  const std::string xmf = slurp(dir.file("fields.xmf"));
  CHECK_THAT(xmf, Catch::Contains("<Grid Name=\"elements\""));
  CHECK_THAT(xmf, !Catch::Contains("<Grid Name=\"beams\""));
  CHECK_THAT(xmf, !Catch::Contains("Polyline"));
}

namespace {

// A copy of `good` named `name` in `dir`, changed by `change` (given the open file).
template <class F>
std::string edited_copy(const TempDir& dir, const std::string& good, const std::string& name,
                        F&& change) {
  const std::string p = dir.file(name);
  fs::copy_file(good, p, fs::copy_options::overwrite_existing);
  H5 f{H5Fopen(p.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose};
  REQUIRE(f.id >= 0);
  change(f.id);
  return p;
}

void put_dataset(hid_t f, const char* name, hid_t type, const void* data) {
  H5 ds{H5Dopen2(f, name, H5P_DEFAULT), H5Dclose};
  REQUIRE(H5Dwrite(ds.id, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) >= 0);
}

void put_attr(hid_t f, const char* group, const char* name, hid_t type, const void* v) {
  INFO(group << "/" << name);
  H5 g{H5Gopen2(f, group, H5P_DEFAULT), H5Gclose};
  H5 a{H5Aopen(g.id, name, H5P_DEFAULT), H5Aclose};
  REQUIRE(a.id >= 0);
  REQUIRE(H5Awrite(a.id, type, v) >= 0);
}

// The 3-vectors of every beam's reference field `get`, row `k` changed by `change`.
template <class G, class C>
std::vector<double> ref_rows(const std::vector<BeamRef>& refs, G&& get, std::size_t k, C&& change) {
  std::vector<double> v;
  for (std::size_t b = 0; b < refs.size(); ++b) {
    Vec3 u = get(refs[b]);
    if (b == k) u = change(u);
    v.insert(v.end(), {u.x(), u.y(), u.z()});
  }
  return v;
}

}  // namespace

TEST_CASE("Sample file: every bad beam reference, shape and report value is named", "[output]") {
  TempDir dir("sample_refs");
  const Sample s = small_sample();
  const std::vector<BeamRef> refs = stress_free_refs(s, {});
  const std::string good = dir.file("good.h5");
  save_sample(good, s, refs, {}, "", 1);
  REQUIRE(load_sample(good).size() == 5);
  const auto edit = [&](const std::string& name, auto&& change) {
    return edited_copy(dir, good, name, change);
  };
  const auto doubles = [&](const std::string& name, const char* ds, std::vector<double> v) {
    return edit(name, [&](hid_t f) { put_dataset(f, ds, H5T_NATIVE_DOUBLE, v.data()); });
  };
  const auto report_attr = [&](const std::string& name, const char* attr, double v) {
    return edit(name, [&](hid_t f) { put_attr(f, "report", attr, H5T_NATIVE_DOUBLE, &v); });
  };
  std::vector<double> beam_radius, length0;
  for (const auto& r : refs) {
    beam_radius.push_back(r.radius);
    length0.push_back(r.length0);
  }
  // The beam radius is in no stress-free check: refused by its own.
  for (const double bad : {0.0, std::numeric_limits<double>::quiet_NaN()}) {
    std::vector<double> v = beam_radius;
    v[2] = bad;
    expect_user_error(doubles("brad.h5", "beam_ref/radius", v),
                      "dataset 'beam_ref/radius' row 2: expected a radius > 0, found");
  }
  {
    std::vector<double> v = length0;
    v[1] = -v[1];
    expect_user_error(doubles("lneg.h5", "beam_ref/length0", v),
                      "dataset 'beam_ref/length0' row 1: expected a length > 0, found -");
    // 1e-7 relative off the elements' distance: not a stress-free reference (1e-9 is).
    v = length0;
    v[1] *= 1.0 + 1e-7;
    expect_user_error(doubles("l7.h5", "beam_ref/length0", v),
                      "group 'beam_ref' row 1: expected the reference of a stress-free beam");
  }
  // Both perpendiculars of a beam scaled alike agree with each other: only their norm tells.
  const auto twice = [](const Vec3& u) -> Vec3 { return 2.0 * u; };
  const auto perp1 = ref_rows(
      refs, [](const BeamRef& r) { return r.perp1; }, 1, twice);
  const auto perp2 = ref_rows(
      refs, [](const BeamRef& r) { return r.perp2; }, 1, twice);
  expect_user_error(edit("perps.h5",
                         [&](hid_t f) {
                           put_dataset(f, "beam_ref/perp1", H5T_NATIVE_DOUBLE, perp1.data());
                           put_dataset(f, "beam_ref/perp2", H5T_NATIVE_DOUBLE, perp2.data());
                         }),
                    "dataset 'beam_ref/perp1' row 1: expected a unit vector, found");
  expect_user_error(
      edit("perp2.h5",
           [&](hid_t f) { put_dataset(f, "beam_ref/perp2", H5T_NATIVE_DOUBLE, perp2.data()); }),
      "dataset 'beam_ref/perp2' row 1: expected a unit vector, found");
  // A perpendicular along its end's axis: unit, and both ends agree, but no twist reference
  // (the run would blow up instead of refusing the file).
  const auto p1_own = ref_rows(
      refs, [](const BeamRef& r) { return r.perp1; }, 1, [](const Vec3& u) { return u; });
  const auto p1_axial = ref_rows(
      refs, [](const BeamRef& r) { return r.perp1; }, 1, [&](const Vec3&) { return refs[1].dir1; });
  const auto p2_axial = ref_rows(
      refs, [](const BeamRef& r) { return r.perp2; }, 1, [&](const Vec3&) { return refs[1].dir2; });
  const auto perps_of = [&](const std::string& name, const std::vector<double>& p1,
                            const std::vector<double>& p2) {
    return edit(name, [&](hid_t f) {
      put_dataset(f, "beam_ref/perp1", H5T_NATIVE_DOUBLE, p1.data());
      put_dataset(f, "beam_ref/perp2", H5T_NATIVE_DOUBLE, p2.data());
    });
  };
  expect_user_error(perps_of("axial_perps.h5", p1_axial, p2_axial),
                    "dataset 'beam_ref/perp1' row 1: expected a vector at right angles to "
                    "beam_ref/dir1 (the beam axis), found one at cosine 1");
  expect_user_error(perps_of("axial_perp2.h5", p1_own, p2_axial),
                    "dataset 'beam_ref/perp2' row 1: expected a vector at right angles to "
                    "beam_ref/dir2 (the beam axis), found one at cosine 1");
  // The first end's chord reversed (the second end's is checked above).
  expect_user_error(doubles("dir1.h5", "beam_ref/dir1",
                            ref_rows(
                                refs, [](const BeamRef& r) { return r.dir1; }, 1,
                                [](const Vec3& u) -> Vec3 { return -u; })),
                    "group 'beam_ref' row 1: expected the reference of a stress-free beam");
  // An element radius that is not finite (the volume fraction would say it otherwise).
  {
    std::vector<double> v = s.radius;
    v[3] = std::numeric_limits<double>::infinity();
    expect_user_error(doubles("rinf.h5", "radius", v),
                      "dataset 'radius' row 3: expected a radius > 0, found inf");
  }
  // A quaternion of norm 1 + 1e-8: far above round-off, though it leaves vectors unchanged.
  {
    std::vector<double> q(20, 0.0);
    for (std::size_t i = 0; i < 5; ++i) q[4 * i] = 1.0;
    q[8] = 1.0 + 1e-8;
    expect_user_error(doubles("q8.h5", "orientation", q),
                      "dataset 'orientation' row 2: expected a unit quaternion");
  }
  // The report's counts: the beam count too.
  const std::int64_t five = 5;
  expect_user_error(
      edit("beams.h5", [&](hid_t f) { put_attr(f, "report", "beams", H5T_NATIVE_INT64, &five); }),
      "group 'report' describes 5 elements and 5 beams, the datasets hold 5 and 4");
  expect_user_error(
      edit("cmax.h5",
           [&](hid_t f) { put_attr(f, "report", "cardinal_max", H5T_NATIVE_INT64, &five); }),
      "gives cardinal_max 5, the datasets give 2");
  // Each real criterion the tests above leave alone.
  expect_user_error(report_attr("rstd.h5", "radius_std", s.report.radius_std * 1.01),
                    "group 'report' gives radius_std ");
  expect_user_error(report_attr("rmin.h5", "radius_min", 2e-4),
                    "gives radius_min 0.0002, the datasets give 0.00025");
  expect_user_error(report_attr("rmean.h5", "radius_mean", 3e-4), "gives radius_mean 0.0003");
  expect_user_error(report_attr("fdev.h5", "fabric_deviator", s.report.fabric_deviator + 0.01),
                    "group 'report' gives fabric_deviator ");
  {
    std::vector<double> fab(9);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) fab[static_cast<std::size_t>(3 * i + j)] = s.report.fabric(i, j);
    fab[8] += 0.1;
    expect_user_error(doubles("f22.h5", "report/fabric", fab), "group 'report' gives fabric[2][2]");
  }
  // The shape: a cylinder of length 0, a kind that is neither.
  const double zero = 0.0;
  expect_user_error(
      edit("len0.h5", [&](hid_t f) { put_attr(f, "shape", "length", H5T_NATIVE_DOUBLE, &zero); }),
      "attributes 'shape/radius' and 'shape/length': expected lengths > 0, found 0.0007 and 0");
  expect_user_error(edit("sphere.h5",
                         [](hid_t f) {
                           H5 t{H5Tcopy(H5T_C_S1), H5Tclose};
                           H5Tset_size(t.id, H5T_VARIABLE);
                           H5Tset_cset(t.id, H5T_CSET_UTF8);
                           const char* kind = "sphere";
                           REQUIRE(H5Adelete_by_name(f, "shape", "kind", H5P_DEFAULT) >= 0);
                           H5 sp{H5Screate(H5S_SCALAR), H5Sclose};
                           H5 a{H5Acreate_by_name(f, "shape", "kind", t.id, sp.id, H5P_DEFAULT,
                                                  H5P_DEFAULT, H5P_DEFAULT),
                                H5Aclose};
                           REQUIRE(H5Awrite(a.id, t.id, &kind) >= 0);
                         }),
                    "shape kind 'sphere', expected box or cylinder");
  // A box with a side of 0.
  Sample b = s;
  b.shape.kind = ShapeKind::box;
  compute_report(b);
  const std::string box = dir.file("box.h5");
  save_sample(box, b, refs, {}, "", 1);
  REQUIRE(load_sample(box).shape.kind == ShapeKind::box);
  const std::string flat = edited_copy(dir, box, "flat.h5", [&](hid_t f) {
    const double size[3] = {1e-3, 0.0, 3e-3};
    put_attr(f, "shape", "size", H5T_NATIVE_DOUBLE, size);
  });
  expect_user_error(flat,
                    "attribute 'shape/size': expected 3 lengths > 0, found [0.001, 0, 0.003]");
  // A directory is not a sample file.
  fs::create_directories(dir.path / "dir.h5");
  expect_user_error(dir.file("dir.h5"), "is a directory, not a sample file");
}

TEST_CASE("Sample file: units of every dataset, the histograms are formed again", "[output]") {
  TempDir dir("sample_units");
  const Sample s = small_sample();
  const std::string path = saved_sample(dir, s, "s.h5");
  {
    H5 f{H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose};
    REQUIRE(f.id >= 0);
    const std::pair<const char*, const char*> units[] = {
        {"position", "m"},         {"radius", "m"},          {"orientation", "1"},
        {"beam_ref/length0", "m"}, {"beam_ref/radius", "m"}, {"beam_ref/dir1", "1"},
        {"beam_ref/dir2", "1"},    {"beam_ref/perp1", "1"},  {"beam_ref/perp2", "1"},
        {"report/fabric", "1"}};
    for (const auto& [ds, u] : units) {
      INFO(ds);
      CHECK(read_attr_string(f.id, ds, "units") == u);
    }
  }
  // The file stores no radius or direction histogram: the loaded report has them all the same.
  const Sample l = load_sample(path);
  REQUIRE(!s.report.radius_histogram.empty());
  CHECK(l.report.radius_histogram == s.report.radius_histogram);
  CHECK(l.report.direction_histogram == s.report.direction_histogram);
  CHECK(l.report.direction_density_min == s.report.direction_density_min);
  CHECK(l.report.direction_density_max == s.report.direction_density_max);
  CHECK(l.report.direction_density_max > 0.0);
}

namespace {

// A run of the small sample's file: no groups, no test, curves of the step only.
RunConfig file_config(const std::string& sample_path) {
  RunConfig c = test::basic_config();
  c.sample.source = SampleSource::file;
  c.sample.file = sample_path;
  c.stop.max_steps = 200;
  c.output.curves = {"step"};
  c.output.fields = false;
  c.deck_text = "sample: {source: file}\n";
  return c;
}

RunOptions quiet_into(const TempDir& dir, const std::string& sub) {
  RunOptions opt;
  opt.out_dir = dir.file(sub);
  opt.quiet = true;
  opt.threads = 1;
  return opt;
}

}  // namespace

TEST_CASE("Runner: summary.yaml and the distribution CSVs hold the sample's report", "[output]") {
  TempDir dir("runner_report");
  const std::string path = saved_sample(dir, small_sample(), "in.h5");
  const RunOptions opt = quiet_into(dir, "out");
  REQUIRE(sample_config(file_config(path), "audit.yaml", opt) == 0);
  const SampleReport r = load_sample(opt.out_dir + "/sample.h5").report;
  REQUIRE(r.radius_min < r.radius_max);

  const YAML::Node y = YAML::LoadFile(opt.out_dir + "/summary.yaml")["sample"];
  CHECK(y["elements"].as<std::int64_t>() == 5);
  CHECK(y["beams"].as<std::int64_t>() == 4);
  CHECK(y["volume_fraction"].as<double>() == r.volume_fraction);
  CHECK(y["cardinal_mean"].as<double>() == r.cardinal_mean);
  CHECK(y["cardinal_min"].as<std::int64_t>() == r.cardinal_min);
  CHECK(y["cardinal_max"].as<std::int64_t>() == r.cardinal_max);
  CHECK(y["cardinal_histogram"].as<std::vector<std::int64_t>>() == r.cardinal_histogram);
  CHECK(y["fabric_deviator"].as<double>() == r.fabric_deviator);
  CHECK(y["direction_density_min"].as<double>() == r.direction_density_min);
  CHECK(y["direction_density_max"].as<double>() == r.direction_density_max);
  CHECK(y["radius_mean_m"].as<double>() == r.radius_mean);
  CHECK(y["radius_std_m"].as<double>() == r.radius_std);
  CHECK(y["radius_min_m"].as<double>() == r.radius_min);
  CHECK(y["radius_max_m"].as<double>() == r.radius_max);
  CHECK(y["radius_histogram"].as<std::vector<std::int64_t>>() == r.radius_histogram);
  CHECK(y["mean_overlap_m"].as<double>() == r.mean_overlap);
  CHECK(y["max_overlap_m"].as<double>() == r.max_overlap);
  CHECK(y["dropped_edges"].as<std::int64_t>() == 11);
  CHECK(y["surface_fraction"].as<double>() == r.surface_fraction);
  CHECK(r.surface_fraction != r.fabric_deviator);

  std::vector<std::string> cols;
  const auto card = read_csv(opt.out_dir + "/cardinal_histogram.csv", cols);
  CHECK(cols == std::vector<std::string>{"beams", "elements"});
  REQUIRE(card.size() == r.cardinal_histogram.size());
  for (std::size_t k = 0; k < card.size(); ++k)
    CHECK(card[k] == std::vector<double>{static_cast<double>(k),
                                         static_cast<double>(r.cardinal_histogram[k])});
  // Equal bins from the least radius to the largest, end to end.
  const auto rad = read_csv(opt.out_dir + "/radius_histogram.csv", cols);
  REQUIRE(rad.size() == r.radius_histogram.size());
  REQUIRE(rad.size() == static_cast<std::size_t>(kRadiusBins));
  const double w = (r.radius_max - r.radius_min) / kRadiusBins;
  for (std::size_t k = 0; k < rad.size(); ++k) {
    CHECK(rad[k][0] == Approx(r.radius_min + w * static_cast<double>(k)).epsilon(1e-12));
    CHECK(rad[k][1] == Approx(r.radius_min + w * static_cast<double>(k + 1)).epsilon(1e-12));
    CHECK(rad[k][2] == static_cast<double>(r.radius_histogram[k]));
  }
  CHECK(rad.front()[0] == r.radius_min);
  CHECK(rad.back()[1] == r.radius_max);
  // Density: beams in the bin over the isotropic expectation beams / bins.
  const auto dirs = read_csv(opt.out_dir + "/direction_histogram.csv", cols);
  REQUIRE(dirs.size() == static_cast<std::size_t>(kPolarBins * kAzimuthBins));
  double beams = 0.0, density_max = 0.0;
  for (const auto& row : dirs) {
    beams += row[4];
    CHECK(row[5] == Approx(row[4] / (4.0 / (kPolarBins * kAzimuthBins))).epsilon(1e-12));
    density_max = std::max(density_max, row[5]);
  }
  CHECK(beams == 4.0);
  CHECK(density_max == Approx(r.direction_density_max).epsilon(1e-12));
}

TEST_CASE(
    "Runner: a link among the outputs, or a directory at a temporary name, is refused before "
    "anything is removed",
    "[output]") {
  TempDir dir("runner_clear");
  const std::string path = saved_sample(dir, small_sample(), "in.h5");
  const RunConfig c = file_config(path);

  // A link where a run writes a file (to a file, or dangling) is refused, nothing written
  // through it.
  const RunOptions opt = quiet_into(dir, "linked");
  fs::create_directories(opt.out_dir);
  write_text(dir.file("target.csv"), "kept\n");
  fs::create_symlink(dir.file("target.csv"), opt.out_dir + "/curves.csv");
  fs::create_symlink(dir.file("nowhere.yaml"), opt.out_dir + "/summary.yaml");
  check_throws([&] { run_config(c, "audit.yaml", opt); },
               "curves.csv: exists and is not a regular file (a link)");
  CHECK(slurp(dir.file("target.csv")) == "kept\n");
  fs::remove(opt.out_dir + "/curves.csv");
  check_throws([&] { run_config(c, "audit.yaml", opt); },
               "summary.yaml: exists and is not a regular file (a link)");
  CHECK(!fs::exists(dir.file("nowhere.yaml")));

  // The names summary.yaml and fields.xmf are written under before their rename: a
  // directory there stops the run before anything is removed (it would fail only at the
  // end, after the time loop), and a stale file there is removed. (An earlier summary that
  // would outlive a failed run: "cli: a killed run keeps its test records*".)
  const RunOptions o2 = quiet_into(dir, "tmp_names");
  REQUIRE(run_config(c, "audit.yaml", o2) == 0);
  REQUIRE(fs::exists(o2.out_dir + "/summary.yaml"));
  const YAML::Node run = YAML::LoadFile(o2.out_dir + "/summary.yaml")["run"];
  CHECK(run["steps"].as<std::int64_t>() == 200);
  CHECK(run["bond_steps_per_second"].as<double>() ==
        Approx(4.0 * run["steps_per_second"].as<double>()).epsilon(1e-12));
  CHECK(run["steps_per_second"].as<double>() > 0.0);
  RunConfig with_fields = c;
  with_fields.output.fields = true;
  for (const char* tmp : {"summary.yaml.tmp", "fields.xmf.tmp"}) {
    INFO(tmp);
    const std::string blocked = o2.out_dir + "/" + tmp;
    fs::create_directories(blocked);
    check_throws([&] { run_config(with_fields, "audit.yaml", o2); },
                 std::string(tmp) + ": exists and is not a regular file (a directory)");
    CHECK(fs::is_directory(blocked));                 // not removed
    CHECK(fs::exists(o2.out_dir + "/summary.yaml"));  // nothing removed
    CHECK(fs::exists(o2.out_dir + "/curves.csv"));
    fs::remove(blocked);
    write_text(blocked, "stale\n");
    REQUIRE(run_config(with_fields, "audit.yaml", o2) == 0);
    CHECK_FALSE(fs::exists(blocked));
  }
  // granosim sample writes sample.h5 under sample.h5.tmp first.
  fs::create_directories(o2.out_dir + "/sample.h5.tmp");
  check_throws([&] { sample_config(c, "audit.yaml", o2); },
               "sample.h5.tmp: exists and is not a regular file (a directory)");
  CHECK(fs::exists(o2.out_dir + "/summary.yaml"));
  CHECK_FALSE(fs::exists(o2.out_dir + "/sample.h5"));
}

TEST_CASE("CSV: large negative whole numbers, blank and CRLF lines read", "[output]") {
  // Magnitude, not value, decides the plain-digit form: -1e20 is as long as 1e20.
  CHECK(format_double(-1e20) == "-1e+20");
  CHECK(format_double(-1e15) == "-1e+15");
  CHECK(format_double(-999999999999999.0) == "-999999999999999");
  TempDir dir("csv_lines");
  std::vector<std::string> cols;
  write_text(dir.file("blank.csv"), "a,b\n1,2\n\n  \n3,4\n");
  CHECK(read_csv(dir.file("blank.csv"), cols) == std::vector<std::vector<double>>{{1, 2}, {3, 4}});
  write_text(dir.file("crlf.csv"), "a,b\r\n1,2\r\n");
  CHECK(read_csv(dir.file("crlf.csv"), cols) == std::vector<std::vector<double>>{{1, 2}});
  CHECK(cols == std::vector<std::string>{"a", "b"});
}

TEST_CASE("Sample file: a save that cannot rename leaves no temporary file", "[output]") {
  TempDir dir("sample_save_fail");
  const Sample s = small_sample();
  fs::create_directories(dir.path / "taken.h5" / "inside");
  CHECK_THROWS_AS(save_sample(dir.file("taken.h5"), s, stress_free_refs(s, {}), {}, "", 1),
                  UserError);
  CHECK(!fs::exists(dir.file("taken.h5.tmp")));
  CHECK(fs::is_directory(dir.path / "taken.h5" / "inside"));
}

TEST_CASE(
    "Runner: granosim sample refuses a directory sample.h5 before removing anything, "
    "failure figures",
    "[output]") {
  TempDir dir("runner_sample_dir");
  const std::string path = saved_sample(dir, small_sample(), "in.h5");
  const RunOptions opt = quiet_into(dir, "out");
  fs::create_directories(opt.out_dir + "/sample.h5/inside");
  write_text(opt.out_dir + "/summary.yaml", "earlier\n");
  check_throws([&] { sample_config(file_config(path), "audit.yaml", opt); },
               "sample.h5: exists and is not a regular file (a directory)");
  CHECK(slurp(opt.out_dir + "/summary.yaml") == "earlier\n");

  // With a criterion: the figures of the three break modes, and no other.
  RunConfig c = file_config(path);
  c.failure.criterion = CriterionKind::rankine;
  c.failure.rankine_threshold = 1e30;
  const RunOptions o2 = quiet_into(dir, "failure");
  REQUIRE(run_config(c, "audit.yaml", o2) == 0);
  const YAML::Node y = YAML::LoadFile(o2.out_dir + "/summary.yaml")["failure"];
  CHECK(y["criterion"].as<std::string>() == "rankine");
  CHECK(y["broken_beams"].as<std::int64_t>() == 0);
  std::vector<std::string> modes;
  for (const auto& kv : y["broken_by_mode"]) {
    modes.push_back(kv.first.as<std::string>());
    CHECK(kv.second.as<std::int64_t>() == 0);
  }
  CHECK(modes == std::vector<std::string>{"axial", "bending", "torsion"});
  std::vector<std::string> cols;
  CHECK(read_csv(o2.out_dir + "/broken_beams.csv", cols).empty());
  CHECK(cols == broken_beam_columns());
}

TEST_CASE("Sample file: a bond joined again is named at its later row, in a longer list",
          "[output]") {
  // 17 bonds: more than a sort handles by insertion alone, so that the order of the two
  // equal pairs is the tie-break's.
  TempDir dir("sample_dup17");
  Sample s;
  s.shape.kind = ShapeKind::box;
  s.shape.size = Vec3(20e-3, 2e-3, 2e-3);
  for (int i = 0; i < 17; ++i) {
    s.position.push_back(Vec3(1e-3 * i, i % 2 ? 0.2e-3 : 0.0, 0.0));
    s.radius.push_back(0.4e-3);
  }
  for (Index i = 0; i + 1 < 17; ++i) s.bonds.push_back({i, i + 1});
  s.bonds.push_back({3, 2});  // row 16: the pair of row 2 again
  compute_report(s);
  const std::string path = saved_sample(dir, s, "dup.h5");
  expect_user_error(path, "dataset 'bonds' row 16: elements 2 and 3 are joined again (also row 2)");
}

TEST_CASE("Runner: the last radius bin ends at the largest radius exactly", "[output]") {
  // Radii (exact binary scalings of 0.0926 and 0.758) for which radius_min + 10 × the bin
  // width is not radius_max (one ulp below it), with or without a fused multiply-add.
  TempDir dir("runner_bins");
  const double lo = std::ldexp(0.09256434160066347, -10), hi = std::ldexp(0.7582302462868173, -10);
  REQUIRE(lo + (hi - lo) / 10 * 10 != hi);
  Sample s;
  s.shape.kind = ShapeKind::box;
  s.shape.size = Vec3(10e-3, 10e-3, 10e-3);
  s.position = {Vec3(1e-3, 1e-3, 1e-3), Vec3(4e-3, 1e-3, 1e-3), Vec3(7e-3, 1e-3, 1e-3)};
  s.radius = {lo, 0.5 * (lo + hi), hi};
  s.bonds = {{0, 1}, {1, 2}};
  compute_report(s);
  const std::string path = saved_sample(dir, s, "in.h5");
  const RunOptions opt = quiet_into(dir, "out");
  REQUIRE(sample_config(file_config(path), "audit.yaml", opt) == 0);
  std::vector<std::string> cols;
  const auto rad = read_csv(opt.out_dir + "/radius_histogram.csv", cols);
  REQUIRE(rad.size() == static_cast<std::size_t>(kRadiusBins));
  CHECK(rad.front()[0] == lo);
  CHECK(rad.back()[1] == hi);
}

TEST_CASE(
    "Runner: the direction histogram's bin edges, criteria keys of a sample without a "
    "target",
    "[output]") {
  TempDir dir("runner_dirs");
  const std::string path = saved_sample(dir, small_sample(), "in.h5");
  const RunOptions opt = quiet_into(dir, "out");
  REQUIRE(sample_config(file_config(path), "audit.yaml", opt) == 0);
  std::vector<std::string> cols;
  const auto dirs = read_csv(opt.out_dir + "/direction_histogram.csv", cols);
  CHECK(cols == std::vector<std::string>{"ny_lo", "ny_hi", "azimuth_lo_deg", "azimuth_hi_deg",
                                         "beams", "density"});
  REQUIRE(dirs.size() == static_cast<std::size_t>(kPolarBins * kAzimuthBins));
  for (int band = 0; band < kPolarBins; ++band)
    for (int sector = 0; sector < kAzimuthBins; ++sector) {
      const auto& row = dirs[static_cast<std::size_t>(band * kAzimuthBins + sector)];
      INFO("band " << band << " sector " << sector);
      CHECK(row[0] == Approx(static_cast<double>(band) / kPolarBins));
      CHECK(row[1] == Approx(static_cast<double>(band + 1) / kPolarBins));
      CHECK(row[2] == Approx(-180.0 + 360.0 * sector / kAzimuthBins));
      CHECK(row[3] == Approx(-180.0 + 360.0 * (sector + 1) / kAzimuthBins));
    }
  // A sample file whose deck section names no packing target: no criteria to miss.
  const YAML::Node y = YAML::LoadFile(opt.out_dir + "/summary.yaml")["sample"];
  CHECK(y["criteria_met"].as<bool>());
  CHECK(!y["criteria_misses"]);
}

TEST_CASE(
    "HDF5 fields: an XDMF sidecar that cannot be renamed leaves no temporary file, "
    "an empty sample file is refused",
    "[output]") {
  TempDir dir("fields_xmf_fail");
  fs::create_directories(dir.path / "fields.xmf" / "inside");
  CHECK_THROWS_AS(FieldWriter(dir.path.string(), "", 1), UserError);
  CHECK(!fs::exists(dir.file("fields.xmf.tmp")));

  Sample empty;
  empty.shape.kind = ShapeKind::box;
  empty.shape.size = Vec3(1e-3, 1e-3, 1e-3);
  const std::string path = dir.file("empty.h5");
  save_sample(path, empty, {}, {}, "", 1);
  expect_user_error(path, "dataset 'position' has no rows: a sample needs at least one element");
}

namespace {

// A rod of 6 x 3 x 3 elements (spacing 2 um) inside a cylinder along x of radius 4 um and
// length 12 um, saved as a sample file: a mechanical test in a few hundred steps.
std::string rod_file(const TempDir& dir) {
  const double a = 2e-6;
  Sample s;
  s.shape.kind = ShapeKind::cylinder;
  s.shape.radius = 2.0 * a;
  s.shape.length = 6.0 * a;
  auto idx = [](int i, int j, int k) { return static_cast<Index>((i * 3 + j) * 3 + k); };
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) {
        s.position.emplace_back(a * (i + 0.5), a * (j - 1), a * (k - 1));
        s.radius.push_back(0.5 * a);
      }
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) {
        if (i + 1 < 6) s.bonds.push_back({idx(i, j, k), idx(i + 1, j, k)});
        if (j + 1 < 3) s.bonds.push_back({idx(i, j, k), idx(i, j + 1, k)});
        if (k + 1 < 3) s.bonds.push_back({idx(i, j, k), idx(i, j, k + 1)});
      }
  compute_report(s);
  const std::string path = saved_sample(dir, s, "rod.h5");
  return path;
}

}  // namespace

// io/runner.cpp write_test and LogStreams: summary.yaml's test.* figures and test.csv's
// columns are the mechanical test's own result and records (the same test run in-process).
TEST_CASE("Runner: summary.yaml's test figures and test.csv are the mechanical test's",
          "[output]") {
  TempDir dir("runner_test_records");
  const std::string path = rod_file(dir);
  const Sample loaded = load_sample(path);
  const auto check_run = [&](const RunConfig& c, const std::string& sub) {
    const RunOptions opt = quiet_into(dir, sub);
    REQUIRE(run_config(c, "audit.yaml", opt) == 0);
    std::vector<TestRecord> rec;
    const TestResult res = run_mechanical_test(loaded, c, &rec);
    const YAML::Node t = YAML::LoadFile(opt.out_dir + "/summary.yaml")["test"];
    CHECK(t["records"].as<std::size_t>() == rec.size());
    CHECK(t["unconverged_increments"].as<std::int64_t>() == res.unconverged);
    if (c.test.kind == TestKind::tensile) {
      CHECK(t["young_modulus_Pa"].as<double>() == Approx(res.young_modulus).epsilon(1e-12));
      CHECK(t["poisson_ratio"].as<double>() == Approx(res.poisson_ratio).epsilon(1e-12));
    } else {
      CHECK(t["modulus_Pa"].as<double>() == Approx(res.modulus).epsilon(1e-12));
    }
    CHECK(t["peak_stress_Pa"].as<double>() == Approx(res.peak_stress).epsilon(1e-12));
    CHECK(t["peak_strain"].as<double>() == Approx(res.peak_strain).epsilon(1e-12));
    CHECK(t["failed"].as<bool>() == res.failed);
    std::vector<std::string> cols;
    const auto rows = read_csv(opt.out_dir + "/test.csv", cols);
    REQUIRE(rows.size() == rec.size());
    for (std::size_t k = 0; k < rows.size(); ++k) {
      INFO("record " << k);
      const TestRecord& r = rec[k];
      CHECK(rows[k][0] == static_cast<double>(r.step));
      CHECK(rows[k][1] == Approx(r.time).epsilon(1e-12));
      CHECK(rows[k][2] == Approx(r.strain).epsilon(1e-12));
      CHECK(rows[k][3] == Approx(r.load).epsilon(1e-12));
      CHECK(rows[k][4] == Approx(r.imbalance).epsilon(1e-12).margin(1e-300));
      CHECK(rows[k][5] == Approx(r.stress).epsilon(1e-12));
      CHECK(rows[k][6] == Approx(r.lateral_strain).epsilon(1e-12));
      CHECK(rows[k][7] == (r.converged ? 1.0 : 0.0));
    }
    return std::make_pair(res, rec);
  };
  RunConfig c = file_config(path);
  c.stop.max_steps = 100000;
  c.integrator.damping = DampingKind::local;
  c.integrator.alpha = 0.7;
  c.test.kind = TestKind::tensile;
  c.test.grip_thickness = 1.2e-6;
  c.test.check_interval = 10;
  SECTION("tensile relaxation, some increments short of equilibrium") {
    c.test.method = LoadingMethod::relaxation;
    c.test.increments = 3;
    c.test.max_relax_steps = 40;
    c.test.tolerance = 1e-14;  // out of reach: every increment ends at max_relax_steps
    const auto [res, rec] = check_run(c, "relax");
    CHECK(res.unconverged > 0);
    CHECK(rec.size() == 3);
    CHECK(res.peak_strain != res.peak_stress);
  }
  SECTION("bending to failure under continuous loading") {
    c.test.kind = TestKind::bending;
    c.test.method = LoadingMethod::loading;
    c.test.strain_rate = 1e5;
    c.test.max_strain = 0.05;
    c.failure.criterion = CriterionKind::hydrostatic;
    c.failure.hydrostatic_threshold = 1e7;
    const auto [res, rec] = check_run(c, "bending");
    CHECK(res.failed);
    const YAML::Node run = YAML::LoadFile(dir.file("bending/summary.yaml"))["run"];
    CHECK(run["stop_reason"].as<std::string>() == "test_failure");
    CHECK(run["status"].as<std::string>() == "ok");
    CHECK(res.modulus != res.peak_stress);
    CHECK(rec.size() > 2);
  }
}

namespace {

std::atomic<int> g_late_signals{0};
void count_late_signal(int) { g_late_signals.fetch_add(1); }

std::size_t line_count(const std::string& path) {
  const std::string text = slurp(path);
  return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
}

}  // namespace

// io/runner.cpp InterruptHandlers and Progress, in-process: during the time loop SIGINT stays
// ignored where it was (a shell's background job), SIGTERM is caught once (SA_RESETHAND: a
// second one ends the process), the earlier handlers are back after the run; the progress
// line (stderr, not a terminal: one line per 10 s) says the share of max_steps in percent,
// and nothing with --quiet.
TEST_CASE("Runner: signal dispositions during and after a run, the progress line",
          "[output][signal]") {
  using namespace std::chrono;
  TempDir dir("runner_signals");
  const Sample s = small_sample();
  const std::string path = saved_sample(dir, s, "in.h5");
  RunConfig c = file_config(path);
  c.output.curve_every = 1000;
  struct sigaction ign {
  }, mine{}, old_int{}, old_term{};
  ign.sa_handler = SIG_IGN;
  sigemptyset(&ign.sa_mask);
  mine.sa_handler = count_late_signal;  // a SIGTERM that comes after the run is harmless
  sigemptyset(&mine.sa_mask);
  REQUIRE(sigaction(SIGINT, &ign, &old_int) == 0);
  REQUIRE(sigaction(SIGTERM, &mine, &old_term) == 0);
  struct Outcome {
    int code = -1;
    std::string err;
    struct sigaction during_int {
    }, during_term{}, after_int{}, after_term{};
  };
  // A run of c that gets SIGINT, then SIGTERM, `after_s` seconds after its time loop started.
  const auto run = [&](bool quiet, double after_s, const std::string& sub) {
    RunOptions opt = quiet_into(dir, sub);
    opt.quiet = quiet;
    Outcome o;
    const std::string err = dir.file(sub + ".stderr");
    std::fflush(stderr);
    const int saved = ::dup(2);
    const int fd = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 2);
    ::close(fd);
    std::atomic<bool> done{false};
    std::thread t([&] {
      const auto t0 = steady_clock::now();
      while (!done && line_count(opt.out_dir + "/curves.csv") < 3 &&
             steady_clock::now() - t0 < seconds(30))
        std::this_thread::sleep_for(milliseconds(5));
      sigaction(SIGINT, nullptr, &o.during_int);
      sigaction(SIGTERM, nullptr, &o.during_term);
      const auto t1 = steady_clock::now();
      while (!done && steady_clock::now() - t1 < duration<double>(after_s))
        std::this_thread::sleep_for(milliseconds(5));
      ::kill(::getpid(), SIGINT);  // ignored
      std::this_thread::sleep_for(milliseconds(100));
      if (!done) ::kill(::getpid(), SIGTERM);
    });
    try {
      o.code = run_config(c, "audit.yaml", opt);
    } catch (...) {
      o.code = -2;
    }
    done = true;
    t.join();
    sigaction(SIGINT, nullptr, &o.after_int);
    sigaction(SIGTERM, nullptr, &o.after_term);
    std::fflush(stderr);
    ::dup2(saved, 2);
    ::close(saved);
    o.err = slurp(err);
    return o;
  };
  // Quiet, 1.5 s: no progress line; its speed sizes max_steps of the next run.
  c.stop.max_steps = 2000000000;
  const Outcome q = run(true, 1.5, "quiet");
  const YAML::Node qs = YAML::LoadFile(dir.file("quiet/summary.yaml"))["run"];
  const double sps = qs["steps_per_second"].as<double>();
  // So that the run is at about 5 % after 1 s (and would end after 20 s).
  c.stop.max_steps = static_cast<std::int64_t>(20.0 * sps);
  const Outcome v = run(false, 2.5, "verbose");
  sigaction(SIGINT, &old_int, nullptr);
  sigaction(SIGTERM, &old_term, nullptr);

  for (const Outcome* o : {&q, &v}) {
    INFO(o->err);
    CHECK(o->code == 128 + SIGTERM);
    CHECK(o->during_int.sa_handler == SIG_IGN);
    CHECK(o->during_term.sa_handler != SIG_IGN);
    CHECK(o->during_term.sa_handler != SIG_DFL);
    CHECK(o->during_term.sa_handler != &count_late_signal);
    CHECK((o->during_term.sa_flags & SA_RESETHAND) != 0);
    CHECK(o->after_int.sa_handler == SIG_IGN);
    CHECK(o->after_term.sa_handler == &count_late_signal);
    CHECK_THAT(o->err, Catch::Contains("interrupted by signal 15 (SIGTERM)"));
  }
  CHECK_THAT(q.err, !Catch::Contains("ETA"));
  INFO(v.err);
  const std::regex line(
      R"(\[ *([0-9]+)%\] step ([0-9]+), t = [^,]+, [0-9]+ steps/s, ETA <= [0-9]+ s\n)");
  std::vector<std::smatch> lines;
  for (auto it = std::sregex_iterator(v.err.begin(), v.err.end(), line);
       it != std::sregex_iterator(); ++it)
    lines.push_back(*it);
  CHECK(v.err.find('\r') == std::string::npos);
  REQUIRE(lines.size() == 1);  // 2.5 s: one line, the next one is due 10 s later
  const double percent = std::stod(lines[0][1].str());
  const double step = std::stod(lines[0][2].str());
  CHECK(percent >= 1.0);
  CHECK(std::abs(percent - 100.0 * step / static_cast<double>(c.stop.max_steps)) <= 0.5 + 1e-9);
}

// io/runner.cpp: a run that blows up returns 3 and its summary.yaml says why.
TEST_CASE("Runner: a numerical failure's summary names its status and message", "[output]") {
  TempDir dir("runner_blowup");
  const Sample s = small_sample();
  const std::string path = saved_sample(dir, s, "in.h5");
  RunConfig c = file_config(path);
  c.integrator.auto_time_step = false;
  c.integrator.time_step = 1e-3;  // far above the stability estimate (about 8e-7 s)
  c.stop.max_steps = 5000;
  const RunOptions opt = quiet_into(dir, "out");
  REQUIRE(run_config(c, "audit.yaml", opt) == 3);
  const YAML::Node run = YAML::LoadFile(opt.out_dir + "/summary.yaml")["run"];
  CHECK(run["status"].as<std::string>() == "numerical_failure");
  CHECK_THAT(run["message"].as<std::string>(), Catch::Contains("numerical instability"));
}
