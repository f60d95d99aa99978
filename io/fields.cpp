#include "io/fields.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/model/failure.hpp"
#include "core/model/hydrostatic_criterion.hpp"
#include "core/state/error.hpp"
#include "io/csv.hpp"
#include "io/hdf5_util.hpp"

#ifndef GRANOSIM_VERSION
#define GRANOSIM_VERSION "unknown"
#endif

namespace granosim {

namespace fs = std::filesystem;

std::string snapshot_name(std::int64_t step) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%06lld", static_cast<long long>(step));
  return buf;
}

namespace {

struct SnapshotInfo {
  std::int64_t step;
  double time;
};

}  // namespace

struct FieldWriter::Impl {
  std::string dir;
  std::string h5;
  std::string xmf;
  h5::Context ctx;
  h5::Handle file;
  h5::Handle snapshots;
  bool have_topology = false;
  std::size_t n_elements = 0;
  std::vector<std::int32_t> connectivity;  // M×2, as written in /connectivity/beams
  std::vector<SnapshotInfo> written;

  void write_topology(const Elements& el, const Beams& beams);
  void write_xmf() const;
};

FieldWriter::FieldWriter(const std::string& dir, const std::string& deck_text, std::uint64_t seed)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.dir = dir;
  m.h5 = (fs::path(dir) / "fields.h5").string();
  m.xmf = (fs::path(dir) / "fields.xmf").string();
  m.ctx.file = m.h5;
  std::error_code ec;
  fs::create_directories(dir.empty() ? fs::path(".") : fs::path(dir), ec);
  if (ec) throw UserError(dir + ": cannot create directory: " + ec.message());

  h5::QuietErrors quiet;
  h5::Handle fapl = h5::file_access(m.ctx);
  m.file = h5::check(H5Fcreate(m.h5.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get()), H5Fclose,
                     m.ctx, "(cannot create the file)");
  {
    h5::Handle meta = h5::create_group(m.file.get(), "meta", m.ctx);
    h5::attr_string(meta.get(), "deck", deck_text, m.ctx);
    h5::attr_string(meta.get(), "version", GRANOSIM_VERSION, m.ctx);
    h5::attr_uint64(meta.get(), "seed", seed, m.ctx);
    h5::attr_string(meta.get(), "format", "granosim-fields", m.ctx);
    h5::attr_int64(meta.get(), "format_version", 1, m.ctx);
  }
  h5::Handle gcpl = h5::check(H5Pcreate(H5P_GROUP_CREATE), H5Pclose, m.ctx, "(group list)");
  h5::check(H5Pset_link_creation_order(gcpl.get(), H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED),
            m.ctx, "(group creation order)");
  m.snapshots =
      h5::check(H5Gcreate2(m.file.get(), "snapshots", H5P_DEFAULT, gcpl.get(), H5P_DEFAULT),
                H5Gclose, m.ctx, "group snapshots");
  h5::check(H5Fflush(m.file.get(), H5F_SCOPE_GLOBAL), m.ctx, "(flush)");
  m.write_xmf();
}

FieldWriter::~FieldWriter() {
  if (!impl_) return;
  h5::QuietErrors quiet;
  impl_->snapshots.reset();
  impl_->file.reset();
}

FieldWriter::FieldWriter(FieldWriter&&) noexcept = default;
FieldWriter& FieldWriter::operator=(FieldWriter&&) noexcept = default;

const std::string& FieldWriter::h5_path() const { return impl_->h5; }
const std::string& FieldWriter::xmf_path() const { return impl_->xmf; }
std::size_t FieldWriter::snapshots() const { return impl_->written.size(); }

void FieldWriter::write_events(const FailureLog& log) {
  GRANOSIM_CHECK(impl_ && impl_->file.valid(), "FieldWriter is closed");
  Impl& m = *impl_;
  h5::QuietErrors quiet;
  GRANOSIM_CHECK(!h5::exists(m.file.get(), "events"), "failure events written twice");
  h5::Handle events = h5::create_group(m.file.get(), "events", m.ctx);
  {
    const std::size_t n = log.critical.size();
    std::vector<std::int64_t> step(n), id(n);
    std::vector<double> time(n), pos(3 * n), stress(n);
    for (std::size_t k = 0; k < n; ++k) {
      const CriticalElementEvent& e = log.critical[k];
      step[k] = e.step;
      id[k] = e.element_id;
      time[k] = e.time;
      for (int a = 0; a < 3; ++a) pos[3 * k + static_cast<std::size_t>(a)] = e.position[a];
      stress[k] = e.mean_stress;
    }
    h5::Handle g = h5::create_group(events.get(), "critical", m.ctx);
    h5::write_dataset(g.get(), "step", H5T_STD_I64LE, H5T_NATIVE_INT64, step.data(), n, 0, m.ctx);
    h5::write_doubles(g.get(), "time", time.data(), n, 0, "s", m.ctx);
    h5::write_dataset(g.get(), "element", H5T_STD_I64LE, H5T_NATIVE_INT64, id.data(), n, 0, m.ctx);
    h5::write_doubles(g.get(), "position", pos.data(), n, 3, "m", m.ctx);
    h5::write_doubles(g.get(), "mean_stress", stress.data(), n, 0, "Pa", m.ctx);
  }
  {
    const std::size_t n = log.broken.size();
    std::vector<std::int64_t> step(n), beam(n), ids(2 * n);
    std::vector<double> time(n), mid(3 * n), stress(n);
    std::vector<std::uint8_t> criterion(n), mode(n);
    for (std::size_t k = 0; k < n; ++k) {
      const BrokenBeamEvent& e = log.broken[k];
      step[k] = e.step;
      beam[k] = e.beam;
      ids[2 * k] = e.element1_id;
      ids[2 * k + 1] = e.element2_id;
      time[k] = e.time;
      for (int a = 0; a < 3; ++a) mid[3 * k + static_cast<std::size_t>(a)] = e.midpoint[a];
      criterion[k] = static_cast<std::uint8_t>(e.criterion);
      mode[k] = static_cast<std::uint8_t>(e.mode);
      stress[k] = e.stress;
    }
    h5::Handle g = h5::create_group(events.get(), "broken", m.ctx);
    h5::write_dataset(g.get(), "step", H5T_STD_I64LE, H5T_NATIVE_INT64, step.data(), n, 0, m.ctx);
    h5::write_doubles(g.get(), "time", time.data(), n, 0, "s", m.ctx);
    h5::write_dataset(g.get(), "beam", H5T_STD_I64LE, H5T_NATIVE_INT64, beam.data(), n, 0, m.ctx);
    h5::write_dataset(g.get(), "elements", H5T_STD_I64LE, H5T_NATIVE_INT64, ids.data(), n, 2,
                      m.ctx);
    h5::write_doubles(g.get(), "midpoint", mid.data(), n, 3, "m", m.ctx);
    h5::write_dataset(g.get(), "criterion", H5T_STD_U8LE, H5T_NATIVE_UINT8, criterion.data(), n, 0,
                      m.ctx);
    h5::write_dataset(g.get(), "mode", H5T_STD_U8LE, H5T_NATIVE_UINT8, mode.data(), n, 0, m.ctx);
    h5::write_doubles(g.get(), "stress", stress.data(), n, 0, "Pa", m.ctx);
  }
  h5::check(H5Fflush(m.file.get(), H5F_SCOPE_GLOBAL), m.ctx, "flush of /events");
}

void FieldWriter::close() {
  if (!impl_ || !impl_->file.valid()) return;
  h5::QuietErrors quiet;
  Impl& m = *impl_;
  const bool ok_flush = H5Fflush(m.file.get(), H5F_SCOPE_GLOBAL) >= 0;
  const bool ok_group = m.snapshots.close();
  const bool ok_file = m.file.close();
  if (!ok_flush || !ok_group || !ok_file) m.ctx.fail_write("(close)");
}

void FieldWriter::Impl::write_topology(const Elements& el, const Beams& beams) {
  n_elements = el.size();
  connectivity.resize(2 * beams.size());
  for (std::size_t b = 0; b < beams.size(); ++b) {
    connectivity[2 * b] = beams.first[b];
    connectivity[2 * b + 1] = beams.second[b];
  }
  std::vector<std::int32_t> vertices(n_elements);
  for (std::size_t i = 0; i < n_elements; ++i) vertices[i] = static_cast<std::int32_t>(i);
  h5::Handle g = h5::create_group(file.get(), "connectivity", ctx);
  h5::write_dataset(g.get(), "beams", H5T_STD_I32LE, H5T_NATIVE_INT32, connectivity.data(),
                    beams.size(), 2, ctx);
  h5::write_dataset(g.get(), "vertices", H5T_STD_I32LE, H5T_NATIVE_INT32, vertices.data(),
                    n_elements, 0, ctx);
  have_topology = true;
}

void FieldWriter::write(const Simulation& sim) {
  if (sim.find_stage<HydrostaticCriterion>()) {
    write(sim.step, sim.time, sim.el, sim.beams, sim.mean_stress, sim.critical_step,
          sim.broken_step);
    return;
  }
  std::vector<double> mean_stress;
  mean_stresses(sim, sim.config.failure.volume, mean_stress);
  write(sim.step, sim.time, sim.el, sim.beams, mean_stress, sim.critical_step, sim.broken_step);
}

void FieldWriter::write(std::int64_t step, double time, const Elements& el, const Beams& beams,
                        const std::vector<double>& mean_stress,
                        const std::vector<std::int64_t>& critical_step,
                        const std::vector<std::int64_t>& broken_step) {
  GRANOSIM_CHECK(impl_ && impl_->file.valid(), "FieldWriter is closed");
  Impl& m = *impl_;
  if (!m.written.empty() && m.written.back().step == step) return;

  const std::size_t n = el.size();
  const std::size_t nb = beams.size();
  GRANOSIM_CHECK(el.velocity.size() == n && el.orientation.size() == n && el.radius.size() == n &&
                     el.id.size() == n,
                 "element arrays of different sizes");
  GRANOSIM_CHECK(beams.second.size() == nb && beams.intact.size() == nb,
                 "beam arrays of different sizes");
  GRANOSIM_CHECK(mean_stress.empty() || mean_stress.size() == n, "mean_stress size");
  GRANOSIM_CHECK(critical_step.empty() || critical_step.size() == n, "critical_step size");
  GRANOSIM_CHECK(broken_step.empty() || broken_step.size() == nb, "broken_step size");

  h5::QuietErrors quiet;
  if (!m.have_topology) {
    m.write_topology(el, beams);
  } else {
    GRANOSIM_CHECK(n == m.n_elements, "element count changed between snapshots");
    GRANOSIM_CHECK(2 * nb == m.connectivity.size(), "beam count changed between snapshots");
    for (std::size_t b = 0; b < nb; ++b)
      GRANOSIM_CHECK(
          m.connectivity[2 * b] == beams.first[b] && m.connectivity[2 * b + 1] == beams.second[b],
          "beam connectivity changed between snapshots");
  }

  const std::string name = snapshot_name(step);
  h5::Handle g = h5::create_group(m.snapshots.get(), name, m.ctx);
  h5::attr_int64(g.get(), "step", step, m.ctx);
  h5::attr_double(g.get(), "time", time, m.ctx);

  static_assert(sizeof(Vec3) == 3 * sizeof(double), "Vec3 must be 3 packed doubles");
  h5::write_doubles(g.get(), "position", n ? el.position[0].data() : nullptr, n, 3, "m", m.ctx);
  h5::write_doubles(g.get(), "radius", el.radius.data(), n, 0, "m", m.ctx);
  h5::write_doubles(g.get(), "velocity", n ? el.velocity[0].data() : nullptr, n, 3, "m/s", m.ctx);
  {
    std::vector<double> q(4 * n);
    for (std::size_t i = 0; i < n; ++i) {
      q[4 * i] = el.orientation[i].w();
      q[4 * i + 1] = el.orientation[i].x();
      q[4 * i + 2] = el.orientation[i].y();
      q[4 * i + 3] = el.orientation[i].z();
    }
    h5::write_doubles(g.get(), "orientation", q.data(), n, 4, "1", m.ctx);  // w, x, y, z
  }
  h5::write_dataset(g.get(), "id", H5T_STD_I64LE, H5T_NATIVE_INT64, el.id.data(), n, 0, m.ctx);
  {
    std::vector<double> zeros;
    const double* ms = mean_stress.data();
    if (mean_stress.empty()) {
      zeros.assign(n, 0.0);
      ms = zeros.data();
    }
    h5::write_doubles(g.get(), "mean_stress", ms, n, 0, "Pa", m.ctx);
  }
  {
    std::vector<std::int64_t> cs = critical_step;
    if (cs.empty()) cs.assign(n, -1);
    std::vector<std::uint8_t> crit(n);
    for (std::size_t i = 0; i < n; ++i) crit[i] = cs[i] >= 0 ? 1 : 0;
    h5::write_dataset(g.get(), "critical", H5T_STD_U8LE, H5T_NATIVE_UINT8, crit.data(), n, 0,
                      m.ctx);
    h5::write_dataset(g.get(), "critical_step", H5T_STD_I64LE, H5T_NATIVE_INT64, cs.data(), n, 0,
                      m.ctx);
  }
  h5::check(H5Lcreate_hard(m.file.get(), "/connectivity/beams", g.get(), "beams", H5P_DEFAULT,
                           H5P_DEFAULT),
            m.ctx, "link " + name + "/beams");
  h5::write_dataset(g.get(), "intact", H5T_STD_U8LE, H5T_NATIVE_UINT8, beams.intact.data(), nb, 0,
                    m.ctx);
  {
    std::vector<std::int64_t> bs = broken_step;
    if (bs.empty()) bs.assign(nb, -1);
    h5::write_dataset(g.get(), "broken_step", H5T_STD_I64LE, H5T_NATIVE_INT64, bs.data(), nb, 0,
                      m.ctx);
  }
  if (!g.close()) m.ctx.fail_write("group " + name);
  h5::check(H5Fflush(m.file.get(), H5F_SCOPE_GLOBAL), m.ctx, "(flush)");
  m.written.push_back({step, time});
  m.write_xmf();
}

namespace {

void data_item(std::ostream& os, const std::string& indent, std::size_t rows, std::size_t cols,
               const char* number_type, int precision, const std::string& path) {
  os << indent << "<DataItem Dimensions=\"" << rows;
  if (cols) os << ' ' << cols;
  os << "\" NumberType=\"" << number_type << "\" Precision=\"" << precision << "\" Format=\"HDF\">"
     << path << "</DataItem>\n";
}

void attribute(std::ostream& os, const std::string& indent, const char* name, const char* type,
               const char* center, std::size_t rows, std::size_t cols, const char* number_type,
               int precision, const std::string& path) {
  os << indent << "<Attribute Name=\"" << name << "\" AttributeType=\"" << type << "\" Center=\""
     << center << "\">\n";
  data_item(os, indent + "  ", rows, cols, number_type, precision, path);
  os << indent << "</Attribute>\n";
}

}  // namespace

void FieldWriter::Impl::write_xmf() const {
  const std::size_t n = n_elements;
  const std::size_t nb = connectivity.size() / 2;
  const std::string h5name = "fields.h5";  // relative: the sidecar sits next to the file
  std::ostringstream os;
  os << "<?xml version=\"1.0\" ?>\n"
     << "<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
     << "<Xdmf Version=\"3.0\" xmlns:xi=\"http://www.w3.org/2001/XInclude\">\n"
     << "  <Domain>\n"
     << "    <Grid Name=\"granosim\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const auto& s : written) {
    const std::string base = h5name + ":/snapshots/" + snapshot_name(s.step) + "/";
    const std::string in = "        ";
    os << "      <Grid Name=\"step " << s.step
       << "\" GridType=\"Collection\" CollectionType=\"Spatial\">\n"
       << in << "<Time Value=\"" << format_double(s.time) << "\"/>\n";
    if (n > 0) {
      os << in << "<Grid Name=\"elements\" GridType=\"Uniform\">\n"
         << in << "  <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n
         << "\" NodesPerElement=\"1\">\n";
      data_item(os, in + "    ", n, 0, "Int", 4, h5name + ":/connectivity/vertices");
      os << in << "  </Topology>\n" << in << "  <Geometry GeometryType=\"XYZ\">\n";
      data_item(os, in + "    ", n, 3, "Float", 8, base + "position");
      os << in << "  </Geometry>\n";
      const std::string ai = in + "  ";
      attribute(os, ai, "radius", "Scalar", "Node", n, 0, "Float", 8, base + "radius");
      attribute(os, ai, "velocity", "Vector", "Node", n, 3, "Float", 8, base + "velocity");
      attribute(os, ai, "mean_stress", "Scalar", "Node", n, 0, "Float", 8, base + "mean_stress");
      attribute(os, ai, "critical", "Scalar", "Node", n, 0, "UChar", 1, base + "critical");
      attribute(os, ai, "critical_step", "Scalar", "Node", n, 0, "Int", 8, base + "critical_step");
      attribute(os, ai, "id", "Scalar", "Node", n, 0, "Int", 8, base + "id");
      os << in << "</Grid>\n";
    }
    if (n > 0 && nb > 0) {
      os << in << "<Grid Name=\"beams\" GridType=\"Uniform\">\n"
         << in << "  <Topology TopologyType=\"Polyline\" NumberOfElements=\"" << nb
         << "\" NodesPerElement=\"2\">\n";
      data_item(os, in + "    ", nb, 2, "Int", 4, base + "beams");
      os << in << "  </Topology>\n" << in << "  <Geometry GeometryType=\"XYZ\">\n";
      data_item(os, in + "    ", n, 3, "Float", 8, base + "position");
      os << in << "  </Geometry>\n";
      const std::string ai = in + "  ";
      attribute(os, ai, "intact", "Scalar", "Cell", nb, 0, "UChar", 1, base + "intact");
      attribute(os, ai, "broken_step", "Scalar", "Cell", nb, 0, "Int", 8, base + "broken_step");
      os << in << "</Grid>\n";
    }
    os << "      </Grid>\n";
  }
  os << "    </Grid>\n"
     << "  </Domain>\n"
     << "</Xdmf>\n";

  const std::string tmp = xmf + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    out << os.str();
    out.flush();
    if (!out) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw UserError(xmf + ": cannot write (temporary file " + tmp + ")");
    }
  }
  std::error_code ec;
  fs::rename(tmp, xmf, ec);
  if (ec) {
    const std::string why = ec.message();
    fs::remove(tmp, ec);  // no temporary file left behind
    throw UserError(xmf + ": cannot write: " + why);
  }
}

}  // namespace granosim
