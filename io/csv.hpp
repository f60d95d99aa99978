// CSV curves (DESIGN.md 5): one header line of unit-suffixed column names (`time_s`,
// `force_N`), one row per output step, flushed after every row so that a killed run keeps
// its curve so far. Numbers are written in the shortest form that reads back bit-exact.
#pragma once

#include <cstdio>
#include <string>
#include <vector>

namespace granosim {

class CsvWriter {
 public:
  // Creates (truncates) path and writes the header. UserError if the file cannot be opened.
  CsvWriter(const std::string& path, std::vector<std::string> columns);
  ~CsvWriter();
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;
  CsvWriter(CsvWriter&& other) noexcept;
  CsvWriter& operator=(CsvWriter&& other) noexcept;

  // One row, one value per column. A NaN/Inf or a wrong value count is an InternalError
  // (blow-ups are caught by the stability guard before anything is written).
  // flush = false leaves the row in the buffer until the next flush() (a batch of rows).
  void row(const std::vector<double>& values, bool flush = true);
  void flush();
  void close();  // flush and close; further rows are an InternalError

  const std::string& path() const { return path_; }
  const std::vector<std::string>& columns() const { return columns_; }
  std::size_t rows_written() const { return rows_; }

 private:
  std::string path_;
  std::vector<std::string> columns_;
  std::FILE* file_ = nullptr;
  std::size_t rows_ = 0;
};

// Read a CSV written by CsvWriter (or any numeric CSV with one header line). Fills columns
// with the header names; returns the rows. UserError naming path:line on a bad file.
std::vector<std::vector<double>> read_csv(const std::string& path,
                                          std::vector<std::string>& columns);

// One-shot table (e.g. sample criteria histograms): header plus all rows.
void write_csv_table(const std::string& path, const std::vector<std::string>& columns,
                     const std::vector<std::vector<double>>& rows);

// Shortest decimal text that parses back to exactly v (std::to_chars), whole numbers below
// 1e15 in plain digits ("100000", not "1e+05"); also used by the summary and XDMF writers.
std::string format_double(double v);

// YAML 1.1 readers (PyYAML) take a number with an exponent for a float only when it has a
// decimal point ("3e-11" is a string there): inserts ".0" before the exponent of such text.
// For the deck and summary writers.
void insert_point_before_exponent(std::string& text);

}  // namespace granosim
