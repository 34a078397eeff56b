#include "aero/util/csv.h"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "aero/util/output_file.h"

namespace aero {
namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

std::vector<std::string> split_cells(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) cells.push_back(trim(cell));
  if (!line.empty() && line.back() == ',') cells.push_back("");
  return cells;
}

}  // namespace

int CsvTable::column(const std::string& name) const {
  for (std::size_t j = 0; j < columns.size(); ++j) {
    if (columns[j] == name) return static_cast<int>(j);
  }
  std::string list;
  for (const auto& c : columns) list += (list.empty() ? "" : ",") + c;
  throw CsvError(path + ": missing column '" + name + "' (columns: " + list + ")");
}

bool CsvTable::has_column(const std::string& name) const {
  for (const auto& c : columns) {
    if (c == name) return true;
  }
  return false;
}

std::vector<double> CsvTable::values(const std::string& name) const {
  const int j = column(name);
  std::vector<double> out;
  out.reserve(rows.size());
  for (const auto& r : rows) out.push_back(r[j]);
  return out;
}

CsvTable read_csv(const std::string& path, bool allow_non_finite) {
  std::ifstream in(path);
  if (!in) throw CsvError(path + ": cannot open file");
  note_input(path);
  CsvTable table;
  table.path = path;
  std::string line;
  if (!std::getline(in, line)) throw CsvError(path + ": empty file (no header row)");
  table.columns = split_cells(line);
  for (const auto& c : table.columns) {
    if (c.empty()) throw CsvError(path + ":1: empty column name in the header");
  }
  int row = 1;
  while (std::getline(in, line)) {
    ++row;
    if (trim(line).empty()) continue;
    const auto cells = split_cells(line);
    if (cells.size() != table.columns.size()) {
      throw CsvError(path + ":" + std::to_string(row) + ": " + std::to_string(cells.size()) +
                     " values, the header has " + std::to_string(table.columns.size()));
    }
    std::vector<double> values(cells.size());
    for (std::size_t j = 0; j < cells.size(); ++j) {
      const char* begin = cells[j].c_str();
      char* end = nullptr;
      values[j] = std::strtod(begin, &end);
      if (cells[j].empty() || end != begin + cells[j].size()) {
        throw CsvError(path + ":" + std::to_string(row) + ": column '" + table.columns[j] +
                       "' is not a number ('" + cells[j] + "')");
      }
      if (!allow_non_finite && !std::isfinite(values[j])) {
        throw CsvError(path + ":" + std::to_string(row) + ": column '" + table.columns[j] +
                       "' is not finite ('" + cells[j] + "')");
      }
    }
    table.rows.push_back(std::move(values));
  }
  return table;
}

void write_csv(const std::string& path, const std::vector<std::string>& columns,
               const std::vector<std::vector<double>>& rows) {
  std::ofstream out = open_output(path);
  for (std::size_t j = 0; j < columns.size(); ++j) out << (j ? "," : "") << columns[j];
  out << "\n";
  out.precision(17);
  for (const auto& r : rows) {
    for (std::size_t j = 0; j < r.size(); ++j) out << (j ? "," : "") << r[j];
    out << "\n";
  }
  if (!out) throw CsvError(path + ": write failed");
}

}  // namespace aero
