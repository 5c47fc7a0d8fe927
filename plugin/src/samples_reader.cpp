/// @file samples_reader.cpp
/// @brief The files of the `samples` spacing node: CSV, and PLY through the seed reader.
#include "samples_reader.h"

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "files.h"
#include "wellspaced/errors.h"
#include "wellspaced/wellspaced.h"

namespace wellspaced {

namespace {

[[noreturn]] void fail(const std::string& path, const std::string& what) { throw InputError(path + ": " + what); }

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

std::vector<std::string> splitCommas(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) cells.push_back(trim(cell));
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

bool parseNumber(const std::string& s, double& out) {
  if (s.empty()) return false;
  char* end = nullptr;
  out = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size();
}

/// The column names a sample needs: x, y, [z,] spacing.
template <int D>
std::vector<std::string> requiredColumns() {
  std::vector<std::string> names = {"x", "y"};
  if (D == 3) names.push_back("z");
  names.push_back("spacing");
  return names;
}

/// Append one sample after checking it; `where` names it in messages.
template <int D>
void addSample(SpacingSamples<D>& out, const std::string& path, const std::string& where, const double* v) {
  Vec<D> p;
  for (int k = 0; k < D; ++k) {
    if (!std::isfinite(v[k])) fail(path, where + ": expected finite coordinates, got " + fmt::format("{}", v[k]));
    p[k] = v[k];
  }
  if (!(v[D] > 0) || !std::isfinite(v[D]))
    fail(path, where + ": expected a positive finite spacing, got " + fmt::format("{}", v[D]));
  out.points.push_back(p);
  out.spacing.push_back(v[D]);
}

template <int D>
SpacingSamples<D> readCsv(const std::string& path, const std::string& text) {
  SpacingSamples<D> out;
  const std::vector<std::string> names = requiredColumns<D>();
  std::vector<std::size_t> column(names.size());
  for (std::size_t k = 0; k < names.size(); ++k) column[k] = k;  // without a header: x, y, [z,] spacing
  std::istringstream in(text);
  std::string line;
  bool first = true;
  for (int lineNo = 1; std::getline(in, line); ++lineNo) {
    line = trim(line);
    if (line.empty() || line[0] == '#') continue;
    const std::vector<std::string> cells = splitCommas(line);
    const std::string where = "line " + std::to_string(lineNo);
    double probe;
    if (first && !parseNumber(cells[0], probe)) {  // a header naming the columns
      for (std::size_t k = 0; k < names.size(); ++k) {
        std::size_t found = cells.size();
        for (std::size_t c = 0; c < cells.size(); ++c)
          if (cells[c] == names[k]) found = c;
        if (found == cells.size()) fail(path, where + ": the header has no column \"" + names[k] + "\"");
        column[k] = found;
      }
      first = false;
      continue;
    }
    first = false;
    double v[4];
    for (std::size_t k = 0; k < names.size(); ++k) {
      if (column[k] >= cells.size())
        fail(path, where + ": expected at least " + std::to_string(column[k] + 1) + " comma-separated numbers, got " +
                       std::to_string(cells.size()));
      if (!parseNumber(cells[column[k]], v[k]))
        fail(path, where + ": expected a number for " + names[k] + ", got \"" + cells[column[k]] + "\"");
    }
    addSample<D>(out, path, where, v);
  }
  return out;
}

/// PLY through the seed reader: its vertices with their `spacing` property.
template <int D>
SpacingSamples<D> readPly(const std::string& path) {
  const SeedSet seeds = readSeeds(path);
  if (seeds.spacing.empty()) fail(path, "expected a PLY vertex property \"spacing\", the file has none");
  SpacingSamples<D> out;
  for (std::size_t i = 0; i < seeds.points.size(); ++i) {
    double v[4];
    for (int k = 0; k < D; ++k) v[k] = seeds.points[i][k];
    v[D] = seeds.spacing[i];
    addSample<D>(out, path, "vertex " + std::to_string(i), v);
  }
  return out;
}

}  // namespace

template <int D>
SpacingSamples<D> readSpacingSamples(const std::string& path) {
  const std::string ext = extensionOf(path);
  if (ext != "csv" && ext != "ply") fail(path, "expected a samples file ending in .csv or .ply, got \"." + ext + "\"");
  SpacingSamples<D> out = ext == "csv" ? readCsv<D>(path, readWholeFile(path)) : readPly<D>(path);
  if (out.points.empty()) fail(path, "expected at least one sample, got none");
  return out;
}

template SpacingSamples<2> readSpacingSamples<2>(const std::string&);
template SpacingSamples<3> readSpacingSamples<3>(const std::string&);

}  // namespace wellspaced
