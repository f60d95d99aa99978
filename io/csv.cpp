#include "io/csv.hpp"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>
#include <utility>

#include "core/state/error.hpp"

namespace granosim {

std::string format_double(double v) {
  char buf[64];
  // Whole numbers below 1e15 (steps, counts, round lengths) in plain digits: the shortest
  // form would write step 100000 as "1e+05", which reads back exactly but not as a step to
  // grep, awk or a person. Both forms parse to the same double.
  const bool whole = v == std::trunc(v) && std::abs(v) < 1e15;
  auto res = whole ? std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed)
                   : std::to_chars(buf, buf + sizeof buf, v);
  GRANOSIM_CHECK(res.ec == std::errc(), "to_chars failed");
  return std::string(buf, res.ptr);
}

void insert_point_before_exponent(std::string& text) {
  const auto e = text.find('e');
  if (e != std::string::npos && text.find('.') == std::string::npos) text.insert(e, ".0");
}

CsvWriter::CsvWriter(const std::string& path, std::vector<std::string> columns)
    : path_(path), columns_(std::move(columns)) {
  GRANOSIM_CHECK(!columns_.empty(), "CSV " + path_ + " needs at least one column");
  for (const auto& c : columns_)
    GRANOSIM_CHECK(!c.empty() && c.find_first_of(",\n\r\"") == std::string::npos,
                   "bad CSV column name '" + c + "'");
  file_ = std::fopen(path_.c_str(), "w");
  if (!file_) throw UserError(path_ + ": cannot open for writing: " + std::strerror(errno));
  std::string header;
  for (std::size_t i = 0; i < columns_.size(); ++i) {
    if (i) header += ',';
    header += columns_[i];
  }
  header += '\n';
  if (std::fputs(header.c_str(), file_) < 0 || std::fflush(file_) != 0)
    throw UserError(path_ + ": cannot write: " + std::strerror(errno));
}

CsvWriter::~CsvWriter() {
  if (file_) std::fclose(file_);
}

CsvWriter::CsvWriter(CsvWriter&& other) noexcept
    : path_(std::move(other.path_)),
      columns_(std::move(other.columns_)),
      file_(std::exchange(other.file_, nullptr)),
      rows_(other.rows_) {}

CsvWriter& CsvWriter::operator=(CsvWriter&& other) noexcept {
  if (this != &other) {
    if (file_) std::fclose(file_);
    path_ = std::move(other.path_);
    columns_ = std::move(other.columns_);
    file_ = std::exchange(other.file_, nullptr);
    rows_ = other.rows_;
  }
  return *this;
}

void CsvWriter::row(const std::vector<double>& values, bool flush) {
  GRANOSIM_CHECK(file_ != nullptr, "CSV " + path_ + " is closed");
  GRANOSIM_CHECK(values.size() == columns_.size(),
                 "CSV " + path_ + ": " + std::to_string(values.size()) + " values for " +
                     std::to_string(columns_.size()) + " columns");
  std::string line;
  for (std::size_t i = 0; i < values.size(); ++i) {
    // A non-finite value means the state blew up between two guard checks (or a quantity
    // divided by zero): stop as the guard does (exit 3), without writing the row.
    if (!std::isfinite(values[i]))
      throw NumericalError("non-finite value (" + format_double(values[i]) + ") in column " +
                           columns_[i] + " of " + path_ + ", row " + std::to_string(rows_ + 1) +
                           ": the run became numerically unstable");
    if (i) line += ',';
    line += format_double(values[i]);
  }
  line += '\n';
  if (std::fputs(line.c_str(), file_) < 0 || (flush && std::fflush(file_) != 0))
    throw UserError(path_ + ": cannot write: " + std::strerror(errno));
  ++rows_;
}

void CsvWriter::flush() {
  GRANOSIM_CHECK(file_ != nullptr, "CSV " + path_ + " is closed");
  if (std::fflush(file_) != 0) throw UserError(path_ + ": cannot write: " + std::strerror(errno));
}

void CsvWriter::close() {
  if (!file_) return;
  const int rc = std::fclose(file_);
  file_ = nullptr;
  if (rc != 0) throw UserError(path_ + ": cannot write: " + std::strerror(errno));
}

namespace {

std::vector<std::string> split_commas(const std::string& line) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    out.push_back(line.substr(start, comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

}  // namespace

std::vector<std::vector<double>> read_csv(const std::string& path,
                                          std::vector<std::string>& columns) {
  std::ifstream in(path);
  if (!in) throw UserError(path + ": cannot open: " + std::strerror(errno));
  std::string line;
  if (!std::getline(in, line)) throw UserError(path + ": empty file, expected a CSV header");
  columns.clear();
  for (auto& c : split_commas(line)) columns.push_back(trim(c));
  std::vector<std::vector<double>> rows;
  std::size_t line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (trim(line).empty()) continue;
    const auto cells = split_commas(line);
    if (cells.size() != columns.size())
      throw UserError(path + ":" + std::to_string(line_no) + ": " + std::to_string(cells.size()) +
                      " values, header has " + std::to_string(columns.size()) + " columns");
    std::vector<double> r;
    r.reserve(cells.size());
    for (std::size_t i = 0; i < cells.size(); ++i) {
      const std::string cell = trim(cells[i]);
      double v = 0.0;
      const char* first = cell.data();
      const char* last = first + cell.size();
      if (!cell.empty() && *first == '+') ++first;
      auto res = std::from_chars(first, last, v);
      if (cell.empty() || res.ec != std::errc() || res.ptr != last)
        throw UserError(path + ":" + std::to_string(line_no) + ": column " + columns[i] +
                        ": expected a number, found '" + cell + "'");
      r.push_back(v);
    }
    rows.push_back(std::move(r));
  }
  return rows;
}

void write_csv_table(const std::string& path, const std::vector<std::string>& columns,
                     const std::vector<std::vector<double>>& rows) {
  CsvWriter w(path, columns);
  for (const auto& r : rows) w.row(r);
  w.close();
}

}  // namespace granosim
