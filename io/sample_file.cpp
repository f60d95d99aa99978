#include "io/sample_file.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <utility>

#include "core/state/error.hpp"
#include "io/hdf5_util.hpp"

#ifndef GRANOSIM_VERSION
#define GRANOSIM_VERSION "unknown"
#endif

namespace granosim {

namespace fs = std::filesystem;

namespace {

constexpr const char* kFormat = "granosim-sample";
constexpr std::int64_t kFormatVersion = 1;

std::vector<double> pack(const std::vector<Vec3>& v) {
  std::vector<double> out(3 * v.size());
  for (std::size_t i = 0; i < v.size(); ++i)
    for (int k = 0; k < 3; ++k) out[3 * i + static_cast<std::size_t>(k)] = v[i][k];
  return out;
}

template <class F>
std::vector<double> pack_refs(const std::vector<BeamRef>& refs, F field) {
  std::vector<double> out(3 * refs.size());
  for (std::size_t i = 0; i < refs.size(); ++i) {
    const Vec3& v = field(refs[i]);
    for (int k = 0; k < 3; ++k) out[3 * i + static_cast<std::size_t>(k)] = v[k];
  }
  return out;
}

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

std::string vec_text(const Vec3& v) {
  return "[" + num(v[0]) + ", " + num(v[1]) + ", " + num(v[2]) + "]";
}

// The contents of a loaded sample, checked as a deck's values are: a damaged or hand-edited
// file is bad input (exit 2, nothing written), not an internal error or a run on nonsense.
// The stored report must describe these datasets (it is printed and written as the sample's).
void check_contents(const Sample& s, const h5::Context& ctx) {
  const std::size_t n = s.size();
  const auto row = [](const char* ds, std::size_t i) {
    return std::string("dataset '") + ds + "' row " + std::to_string(i) + ": ";
  };
  if (n == 0) ctx.fail_read("dataset 'position' has no rows: a sample needs at least one element");
  for (std::size_t i = 0; i < n; ++i) {
    if (!s.position[i].allFinite())
      ctx.fail_read(row("position", i) + "expected a finite position, found " +
                    vec_text(s.position[i]));
    if (!(s.radius[i] > 0.0 && std::isfinite(s.radius[i])))
      ctx.fail_read(row("radius", i) + "expected a radius > 0, found " + num(s.radius[i]));
    const double q2 = s.orientation[i].squaredNorm();
    if (!(std::abs(q2 - 1.0) <= 1e-9))
      ctx.fail_read(row("orientation", i) + "expected a unit quaternion, found one of norm " +
                    num(std::sqrt(q2)));
  }
  std::vector<std::pair<Index, Index>> pairs;
  pairs.reserve(s.bonds.size());
  for (std::size_t k = 0; k < s.bonds.size(); ++k) {
    const auto [i, j] = s.bonds[k];
    if (i == j)
      ctx.fail_read(row("bonds", k) + "expected two different elements, found [" +
                    std::to_string(i) + ", " + std::to_string(j) + "]");
    pairs.emplace_back(std::min(i, j), std::max(i, j));
  }
  std::vector<std::size_t> order(pairs.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return pairs[a] != pairs[b] ? pairs[a] < pairs[b] : a < b;
  });
  for (std::size_t k = 1; k < order.size(); ++k)
    if (pairs[order[k]] == pairs[order[k - 1]])
      ctx.fail_read(row("bonds", order[k]) + "elements " + std::to_string(pairs[order[k]].first) +
                    " and " + std::to_string(pairs[order[k]].second) +
                    " are joined again (also row " + std::to_string(order[k - 1]) + ")");
  for (std::size_t k = 0; k < s.beam_refs.size(); ++k) {
    const BeamRef& r = s.beam_refs[k];
    if (!(r.length0 > 0.0 && std::isfinite(r.length0)))
      ctx.fail_read(row("beam_ref/length0", k) + "expected a length > 0, found " + num(r.length0));
    if (!(r.radius > 0.0 && std::isfinite(r.radius)))
      ctx.fail_read(row("beam_ref/radius", k) + "expected a radius > 0, found " + num(r.radius));
    const std::pair<const char*, const Vec3*> unit[] = {{"beam_ref/dir1", &r.dir1},
                                                        {"beam_ref/dir2", &r.dir2},
                                                        {"beam_ref/perp1", &r.perp1},
                                                        {"beam_ref/perp2", &r.perp2}};
    for (const auto& [name, v] : unit)
      if (!(std::abs(v->squaredNorm() - 1.0) <= 1e-9))
        ctx.fail_read(row(name, k) + "expected a unit vector, found " + vec_text(*v));
    // Each end's twist reference lies at right angles to its axis: a perpendicular along the
    // axis would pass the checks below and leave the twist to the projection of a null vector
    // (a run that blows up, reported as an instability instead of a bad file).
    const struct {
      const char *perp, *dir;
      double cosine;
    } ends[] = {{"beam_ref/perp1", "beam_ref/dir1", r.perp1.dot(r.dir1)},
                {"beam_ref/perp2", "beam_ref/dir2", r.perp2.dot(r.dir2)}};
    for (const auto& e : ends)
      if (!(std::abs(e.cosine) <= 1e-9))
        ctx.fail_read(row(e.perp, k) + "expected a vector at right angles to " + e.dir +
                      " (the beam axis), found one at cosine " + num(e.cosine));
    // A sample starts stress-free: each beam's reference is the state of its two elements.
    const auto i = static_cast<std::size_t>(s.bonds[k][0]);
    const auto j = static_cast<std::size_t>(s.bonds[k][1]);
    const Vec3 d = s.position[j] - s.position[i];
    const double L = d.norm();
    const Vec3 n1 = s.orientation[i] * r.dir1, n2 = s.orientation[j] * r.dir2;
    const Vec3 t1 = s.orientation[i] * r.perp1, t2 = s.orientation[j] * r.perp2;
    if (!(std::abs(L - r.length0) <= 1e-9 * r.length0) || !((n1 - d / L).norm() <= 1e-9) ||
        !((n2 - d / L).norm() <= 1e-9) || !((t1 - t2).norm() <= 1e-9))
      ctx.fail_read("group 'beam_ref' row " + std::to_string(k) +
                    ": expected the reference of a stress-free beam between elements " +
                    std::to_string(i) + " and " + std::to_string(j) + " (" +
                    (L > 0.0 ? num(L) + " m apart along " + vec_text(d / L)
                             : std::string("at the same position")) +
                    "), found length0 " + num(r.length0) + " and world directions " +
                    vec_text(n1) + ", " + vec_text(n2));
  }
  const ShapeSpec& sh = s.shape;
  const bool box = sh.kind == ShapeKind::box;
  const bool ok = box ? (sh.size.array() > 0.0).all() && sh.size.allFinite()
                      : sh.radius > 0.0 && sh.length > 0.0 && std::isfinite(sh.radius) &&
                            std::isfinite(sh.length);
  if (!ok)
    ctx.fail_read(box ? "attribute 'shape/size': expected 3 lengths > 0, found " + vec_text(sh.size)
                      : "attributes 'shape/radius' and 'shape/length': expected lengths > 0, "
                        "found " + num(sh.radius) + " and " + num(sh.length));
  const SampleReport& r = s.report;
  if (r.elements != static_cast<std::int64_t>(n) ||
      r.beams != static_cast<std::int64_t>(s.bonds.size()))
    ctx.fail_read("group 'report' describes " + std::to_string(r.elements) + " elements and " +
                  std::to_string(r.beams) + " beams, the datasets hold " + std::to_string(n) +
                  " and " + std::to_string(s.bonds.size()));
  double volume = 0.0;
  for (double ri : s.radius) volume += 4.0 / 3.0 * std::numbers::pi * ri * ri * ri;
  const double phi = volume / sh.volume();
  if (!(std::abs(phi - r.volume_fraction) <= 1e-9 * phi))
    ctx.fail_read("group 'report' gives the volume fraction " + num(r.volume_fraction) +
                  ", the radii and the shape give " + num(phi));
}

// Every criterion the stored report gives must be that of the datasets (it is printed, and
// written to summary.yaml and the histogram CSVs as the sample's): formed again from them and
// compared, to round-off (1e-9 relative). The stored values are the ones kept, bit for bit
// (the volume fraction sets every mass). dropped_edges is not checked: only the triangulation
// that made the sample knows it.
void check_report(Sample& s, const h5::Context& ctx) {
  const SampleReport stored = s.report;
  compute_report(s);
  const SampleReport formed = s.report;
  s.report = stored;
  const auto differs = [](double a, double b) {
    return !(std::abs(a - b) <= 1e-9 * std::max(std::abs(a), std::abs(b)) + 1e-300);
  };
  const auto fail = [&](const std::string& what, const std::string& found,
                        const std::string& expected) {
    ctx.fail_read("group 'report' gives " + what + " " + found + ", the datasets give " + expected +
                  " (a damaged or edited file)");
  };
  const std::pair<const char*, std::pair<double, double>> reals[] = {
      {"cardinal_mean", {stored.cardinal_mean, formed.cardinal_mean}},
      {"fabric_deviator", {stored.fabric_deviator, formed.fabric_deviator}},
      {"radius_mean", {stored.radius_mean, formed.radius_mean}},
      {"radius_min", {stored.radius_min, formed.radius_min}},
      {"radius_max", {stored.radius_max, formed.radius_max}},
      {"radius_std", {stored.radius_std, formed.radius_std}},
      {"mean_overlap", {stored.mean_overlap, formed.mean_overlap}},
      {"max_overlap", {stored.max_overlap, formed.max_overlap}},
      {"surface_fraction", {stored.surface_fraction, formed.surface_fraction}}};
  for (const auto& [name, v] : reals)
    if (differs(v.first, v.second)) fail(name, num(v.first), num(v.second));
  if (stored.cardinal_min != formed.cardinal_min)
    fail("cardinal_min", std::to_string(stored.cardinal_min), std::to_string(formed.cardinal_min));
  if (stored.cardinal_max != formed.cardinal_max)
    fail("cardinal_max", std::to_string(stored.cardinal_max), std::to_string(formed.cardinal_max));
  if (stored.cardinal_histogram != formed.cardinal_histogram) {
    std::size_t k = 0;
    while (k < stored.cardinal_histogram.size() && k < formed.cardinal_histogram.size() &&
           stored.cardinal_histogram[k] == formed.cardinal_histogram[k])
      ++k;
    const auto at = [k](const std::vector<std::int64_t>& h) {
      return k < h.size() ? std::to_string(h[k]) : std::string("no row");
    };
    fail("cardinal_histogram row " + std::to_string(k), at(stored.cardinal_histogram),
         at(formed.cardinal_histogram));
  }
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (!(std::abs(stored.fabric(i, j) - formed.fabric(i, j)) <= 1e-9))
        fail("fabric[" + std::to_string(i) + "][" + std::to_string(j) + "]",
             num(stored.fabric(i, j)), num(formed.fabric(i, j)));
}

Vec3 vec_at(const std::vector<double>& a, std::size_t i) {
  return Vec3(a[3 * i], a[3 * i + 1], a[3 * i + 2]);
}

void write_file(hid_t file, const Sample& s, const std::vector<BeamRef>& refs,
                const std::vector<Quat>& orientation, const std::string& deck_section,
                std::uint64_t seed, const h5::Context& ctx) {
  const std::size_t n = s.size();
  const std::size_t nb = s.bonds.size();
  h5::attr_string(file, "format", kFormat, ctx);
  h5::attr_int64(file, "format_version", kFormatVersion, ctx);
  h5::attr_string(file, "version", GRANOSIM_VERSION, ctx);
  h5::attr_uint64(file, "seed", seed, ctx);
  h5::attr_string(file, "deck_section", deck_section, ctx);

  h5::write_doubles(file, "position", pack(s.position).data(), n, 3, "m", ctx);
  h5::write_doubles(file, "radius", s.radius.data(), n, 0, "m", ctx);
  {
    std::vector<double> q(4 * n);
    for (std::size_t i = 0; i < n; ++i) {
      const Quat o = orientation.empty() ? Quat::Identity() : orientation[i];
      q[4 * i] = o.w();
      q[4 * i + 1] = o.x();
      q[4 * i + 2] = o.y();
      q[4 * i + 3] = o.z();
    }
    h5::write_doubles(file, "orientation", q.data(), n, 4, "1", ctx);
  }
  {
    std::vector<std::int32_t> b(2 * nb);
    for (std::size_t k = 0; k < nb; ++k) {
      b[2 * k] = s.bonds[k][0];
      b[2 * k + 1] = s.bonds[k][1];
    }
    h5::write_dataset(file, "bonds", H5T_STD_I32LE, H5T_NATIVE_INT32, b.data(), nb, 2, ctx);
  }
  {
    h5::Handle g = h5::create_group(file, "beam_ref", ctx);
    std::vector<double> length0(nb), radius(nb);
    for (std::size_t k = 0; k < nb; ++k) {
      length0[k] = refs[k].length0;
      radius[k] = refs[k].radius;
    }
    h5::write_doubles(g.get(), "length0", length0.data(), nb, 0, "m", ctx);
    h5::write_doubles(g.get(), "radius", radius.data(), nb, 0, "m", ctx);
    h5::write_doubles(
        g.get(), "dir1",
        pack_refs(refs, [](const BeamRef& r) -> const Vec3& { return r.dir1; }).data(), nb, 3, "1",
        ctx);
    h5::write_doubles(
        g.get(), "dir2",
        pack_refs(refs, [](const BeamRef& r) -> const Vec3& { return r.dir2; }).data(), nb, 3, "1",
        ctx);
    h5::write_doubles(
        g.get(), "perp1",
        pack_refs(refs, [](const BeamRef& r) -> const Vec3& { return r.perp1; }).data(), nb, 3, "1",
        ctx);
    h5::write_doubles(
        g.get(), "perp2",
        pack_refs(refs, [](const BeamRef& r) -> const Vec3& { return r.perp2; }).data(), nb, 3, "1",
        ctx);
  }
  {
    h5::Handle g = h5::create_group(file, "shape", ctx);
    h5::attr_string(g.get(), "kind", s.shape.kind == ShapeKind::box ? "box" : "cylinder", ctx);
    h5::attr_doubles(g.get(), "size", s.shape.size.data(), 3, ctx);
    h5::attr_double(g.get(), "radius", s.shape.radius, ctx);
    h5::attr_double(g.get(), "length", s.shape.length, ctx);
  }
  {
    const SampleReport& r = s.report;
    h5::Handle g = h5::create_group(file, "report", ctx);
    const hid_t id = g.get();
    h5::attr_int64(id, "elements", r.elements, ctx);
    h5::attr_int64(id, "beams", r.beams, ctx);
    h5::attr_double(id, "volume_fraction", r.volume_fraction, ctx);
    h5::attr_double(id, "cardinal_mean", r.cardinal_mean, ctx);
    h5::attr_int64(id, "cardinal_min", r.cardinal_min, ctx);
    h5::attr_int64(id, "cardinal_max", r.cardinal_max, ctx);
    h5::attr_double(id, "fabric_deviator", r.fabric_deviator, ctx);
    h5::attr_double(id, "radius_mean", r.radius_mean, ctx);
    h5::attr_double(id, "radius_min", r.radius_min, ctx);
    h5::attr_double(id, "radius_max", r.radius_max, ctx);
    h5::attr_double(id, "radius_std", r.radius_std, ctx);
    h5::attr_double(id, "mean_overlap", r.mean_overlap, ctx);
    h5::attr_double(id, "max_overlap", r.max_overlap, ctx);
    h5::attr_int64(id, "dropped_edges", r.dropped_edges, ctx);
    h5::attr_double(id, "surface_fraction", r.surface_fraction, ctx);
    h5::write_dataset(id, "cardinal_histogram", H5T_STD_I64LE, H5T_NATIVE_INT64,
                      r.cardinal_histogram.data(), r.cardinal_histogram.size(), 0, ctx);
    double fabric[9];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) fabric[3 * i + j] = r.fabric(i, j);
    h5::write_doubles(id, "fabric", fabric, 3, 3, "1", ctx);
  }
}

}  // namespace

void save_sample(const std::string& path, const Sample& s, const std::vector<BeamRef>& refs,
                 const std::vector<Quat>& orientation, const std::string& deck_section,
                 std::uint64_t seed) {
  GRANOSIM_CHECK(s.radius.size() == s.size(), "sample radius count");
  GRANOSIM_CHECK(refs.size() == s.bonds.size(), "one BeamRef per bond");
  GRANOSIM_CHECK(orientation.empty() || orientation.size() == s.size(),
                 "one orientation per element");
  const std::string tmp = path + ".tmp";
  h5::Context ctx{path, ""};
  h5::QuietErrors quiet;
  try {
    h5::Handle fapl = h5::file_access(ctx);
    h5::Handle file = h5::check(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get()),
                                H5Fclose, ctx, "(cannot create " + tmp + ")");
    write_file(file.get(), s, refs, orientation, deck_section, seed, ctx);
    if (!file.close()) ctx.fail_write("(close)");
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    std::error_code ec2;
    fs::remove(tmp, ec2);
    throw UserError(path + ": cannot write (rename from " + tmp + "): " + ec.message());
  }
}

Sample load_sample(const std::string& path) {
  SampleFileInfo info;
  return load_sample(path, info);
}

Sample load_sample(const std::string& path, SampleFileInfo& info) {
  const h5::Context ctx{path, ""};
  std::error_code ec;
  if (!fs::exists(path, ec)) throw UserError(path + ": sample file not found");
  if (fs::is_directory(path, ec)) throw UserError(path + ": is a directory, not a sample file");
  h5::QuietErrors quiet;
  if (H5Fis_hdf5(path.c_str()) <= 0) throw UserError(path + ": not an HDF5 file");
  h5::Handle file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!file.valid()) throw UserError(path + ": cannot open HDF5 file");
  const hid_t f = file.get();

  if (H5Aexists(f, "format") <= 0 || h5::read_attr_string(f, "format", ctx) != kFormat)
    ctx.fail_read("not a granosim sample file (attribute format is not '" + std::string(kFormat) +
                  "')");
  std::int64_t format_version = 0;
  h5::read_attr(f, "format_version", H5T_NATIVE_INT64, &format_version, 0, ctx);
  if (format_version != kFormatVersion)
    ctx.fail_read("sample format version " + std::to_string(format_version) +
                  ", this granosim reads version " + std::to_string(kFormatVersion));
  info.version = h5::read_attr_string(f, "version", ctx);
  info.deck_section = h5::read_attr_string(f, "deck_section", ctx);
  h5::read_attr(f, "seed", H5T_NATIVE_UINT64, &info.seed, 0, ctx);

  Sample s;
  std::vector<double> buf;
  const std::size_t n = h5::read_dataset(f, "position", H5T_NATIVE_DOUBLE, buf, 3, -1, ctx);
  const auto nn = static_cast<long long>(n);
  s.position.resize(n);
  for (std::size_t i = 0; i < n; ++i) s.position[i] = vec_at(buf, i);
  h5::read_dataset(f, "radius", H5T_NATIVE_DOUBLE, s.radius, 0, nn, ctx);
  h5::read_dataset(f, "orientation", H5T_NATIVE_DOUBLE, buf, 4, nn, ctx);
  s.orientation.resize(n);
  for (std::size_t i = 0; i < n; ++i)
    s.orientation[i] = Quat(buf[4 * i], buf[4 * i + 1], buf[4 * i + 2], buf[4 * i + 3]);

  std::vector<std::int32_t> bonds;
  const std::size_t nb = h5::read_dataset(f, "bonds", H5T_NATIVE_INT32, bonds, 2, -1, ctx);
  const auto nnb = static_cast<long long>(nb);
  s.bonds.resize(nb);
  for (std::size_t k = 0; k < nb; ++k) {
    for (int e = 0; e < 2; ++e) {
      const std::int32_t idx = bonds[2 * k + static_cast<std::size_t>(e)];
      if (idx < 0 || static_cast<std::size_t>(idx) >= n)
        ctx.fail_read("bond " + std::to_string(k) + " refers to element " + std::to_string(idx) +
                      ", the sample has " + std::to_string(n));
    }
    s.bonds[k] = {bonds[2 * k], bonds[2 * k + 1]};
  }

  if (!h5::exists(f, "beam_ref")) ctx.fail_read("missing group 'beam_ref'");
  {
    h5::Handle g(H5Gopen2(f, "beam_ref", H5P_DEFAULT), H5Gclose);
    if (!g.valid()) ctx.fail_read("cannot open group 'beam_ref'");
    std::vector<double> length0, radius, d1, d2, p1, p2;
    h5::read_dataset(f, "beam_ref/length0", H5T_NATIVE_DOUBLE, length0, 0, nnb, ctx);
    h5::read_dataset(f, "beam_ref/radius", H5T_NATIVE_DOUBLE, radius, 0, nnb, ctx);
    h5::read_dataset(f, "beam_ref/dir1", H5T_NATIVE_DOUBLE, d1, 3, nnb, ctx);
    h5::read_dataset(f, "beam_ref/dir2", H5T_NATIVE_DOUBLE, d2, 3, nnb, ctx);
    h5::read_dataset(f, "beam_ref/perp1", H5T_NATIVE_DOUBLE, p1, 3, nnb, ctx);
    h5::read_dataset(f, "beam_ref/perp2", H5T_NATIVE_DOUBLE, p2, 3, nnb, ctx);
    s.beam_refs.resize(nb);
    for (std::size_t k = 0; k < nb; ++k) {
      BeamRef& r = s.beam_refs[k];
      r.length0 = length0[k];
      r.radius = radius[k];
      r.dir1 = vec_at(d1, k);
      r.dir2 = vec_at(d2, k);
      r.perp1 = vec_at(p1, k);
      r.perp2 = vec_at(p2, k);
    }
  }

  if (!h5::exists(f, "shape")) ctx.fail_read("missing group 'shape'");
  {
    h5::Handle g(H5Gopen2(f, "shape", H5P_DEFAULT), H5Gclose);
    if (!g.valid()) ctx.fail_read("cannot open group 'shape'");
    const h5::Context sctx{path, "shape/"};
    const std::string kind = h5::read_attr_string(g.get(), "kind", sctx);
    if (kind == "box")
      s.shape.kind = ShapeKind::box;
    else if (kind == "cylinder")
      s.shape.kind = ShapeKind::cylinder;
    else
      sctx.fail_read("shape kind '" + kind + "', expected box or cylinder");
    h5::read_attr(g.get(), "size", H5T_NATIVE_DOUBLE, s.shape.size.data(), 3, sctx);
    h5::read_attr(g.get(), "radius", H5T_NATIVE_DOUBLE, &s.shape.radius, 0, sctx);
    h5::read_attr(g.get(), "length", H5T_NATIVE_DOUBLE, &s.shape.length, 0, sctx);
  }

  if (!h5::exists(f, "report")) ctx.fail_read("missing group 'report'");
  {
    h5::Handle g(H5Gopen2(f, "report", H5P_DEFAULT), H5Gclose);
    if (!g.valid()) ctx.fail_read("cannot open group 'report'");
    const hid_t id = g.get();
    const h5::Context rctx{path, "report/"};
    SampleReport& r = s.report;
    auto i64 = [&](const char* name, std::int64_t& v) {
      h5::read_attr(id, name, H5T_NATIVE_INT64, &v, 0, rctx);
    };
    auto f64 = [&](const char* name, double& v) {
      h5::read_attr(id, name, H5T_NATIVE_DOUBLE, &v, 0, rctx);
    };
    i64("elements", r.elements);
    i64("beams", r.beams);
    f64("volume_fraction", r.volume_fraction);
    f64("cardinal_mean", r.cardinal_mean);
    i64("cardinal_min", r.cardinal_min);
    i64("cardinal_max", r.cardinal_max);
    f64("fabric_deviator", r.fabric_deviator);
    f64("radius_mean", r.radius_mean);
    f64("radius_min", r.radius_min);
    f64("radius_max", r.radius_max);
    f64("radius_std", r.radius_std);
    f64("mean_overlap", r.mean_overlap);
    f64("max_overlap", r.max_overlap);
    i64("dropped_edges", r.dropped_edges);
    f64("surface_fraction", r.surface_fraction);
    h5::read_dataset(f, "report/cardinal_histogram", H5T_NATIVE_INT64, r.cardinal_histogram, 0, -1,
                     ctx);
    std::vector<double> fabric;
    h5::read_dataset(f, "report/fabric", H5T_NATIVE_DOUBLE, fabric, 3, 3, ctx);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) r.fabric(i, j) = fabric[static_cast<std::size_t>(3 * i + j)];
  }
  check_contents(s, ctx);
  check_report(s, ctx);
  compute_histograms(s);
  return s;
}

}  // namespace granosim
