/// @file seed_reader.cpp
/// @brief Seed sets from any source: `.xyz` text (x y z per line) and PLY (ASCII, or binary of
///        either endianness, any numeric property types, elements in any order).
#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string_view>

#include <fmt/format.h>

#include "files.h"
#include "wellspaced/errors.h"
#include "wellspaced/wellspaced.h"

namespace wellspaced {

namespace {

bool isSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v'; }

/// Splits text into whitespace-separated tokens, counting lines.
class Tokens {
 public:
  Tokens(std::string_view text, std::size_t at) : text_(text), at_(at) {}
  /// The next token on the current line, or "" at the end of the line (which is not consumed).
  std::string_view onLine() {
    while (at_ < text_.size() && text_[at_] != '\n' && isSpace(text_[at_])) ++at_;
    return take();
  }
  /// The next token, across lines; "" at the end of the text.
  std::string_view next() {
    while (at_ < text_.size() && isSpace(text_[at_])) {
      if (text_[at_] == '\n') ++line_;
      ++at_;
    }
    return take();
  }
  /// Skip the rest of the current line and its newline.
  void endLine() {
    while (at_ < text_.size() && text_[at_] != '\n') ++at_;
    if (at_ < text_.size()) {
      ++at_;
      ++line_;
    }
  }
  bool atEnd() const { return at_ >= text_.size(); }
  std::size_t line() const { return line_; }
  std::size_t position() const { return at_; }

 private:
  std::string_view take() {
    const std::size_t start = at_;
    while (at_ < text_.size() && !isSpace(text_[at_])) ++at_;
    return text_.substr(start, at_ - start);
  }
  std::string_view text_;
  std::size_t at_;
  std::size_t line_ = 1;
};

bool parseNumber(std::string_view token, double& value) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  const auto [end, error] = std::from_chars(token.data(), token.data() + token.size(), value);
  return error == std::errc() && end == token.data() + token.size() && !token.empty();
}

std::string quoted(std::string_view s) {
  constexpr std::size_t kShown = 60;
  return "\"" + std::string(s.substr(0, kShown)) + (s.size() > kShown ? "...\"" : "\"");
}

/// `.xyz`: one point per line, its first three numbers x y z (further columns, such as normals,
/// are ignored); blank lines and lines starting with '#' are skipped.
SeedSet readXyz(const std::string& path, const std::string& text) {
  SeedSet seeds;
  Tokens tokens(text, 0);
  while (!tokens.atEnd()) {
    const std::size_t line = tokens.line(), start = tokens.position();
    const std::string_view first = tokens.onLine();
    if (first.empty() || first.front() == '#') {
      tokens.endLine();
      continue;
    }
    std::array<double, 3> p;
    std::string_view token = first;
    for (int k = 0; k < 3; ++k, token = tokens.onLine())
      if (!parseNumber(token, p[k]) || !std::isfinite(p[k])) {
        const std::size_t end = text.find('\n', start);
        std::string_view whole = std::string_view(text).substr(start, end == std::string::npos ? end : end - start);
        while (!whole.empty() && isSpace(whole.back())) whole.remove_suffix(1);
        throw InputError(path + ":" + std::to_string(line) + ": expected three finite numbers x y z, got " +
                         quoted(whole));
      }
    seeds.points.push_back(p);
    tokens.endLine();
  }
  return seeds;
}

// ---------------------------------------------------------------------------------------------
// PLY

enum class PlyEncoding { Ascii, BinaryLittle, BinaryBig };

/// A PLY scalar type: its size in bytes and how to read it.
struct PlyType {
  int bytes = 0;
  bool isFloat = false, isSigned = false;
};

bool plyTypeNamed(std::string_view name, PlyType& type) {
  static const std::pair<const char*, PlyType> kTypes[] = {
      {"char", {1, false, true}},    {"int8", {1, false, true}},    {"uchar", {1, false, false}},
      {"uint8", {1, false, false}},  {"short", {2, false, true}},   {"int16", {2, false, true}},
      {"ushort", {2, false, false}}, {"uint16", {2, false, false}}, {"int", {4, false, true}},
      {"int32", {4, false, true}},   {"uint", {4, false, false}},   {"uint32", {4, false, false}},
      {"float", {4, true, true}},    {"float32", {4, true, true}},  {"double", {8, true, true}},
      {"float64", {8, true, true}}};
  for (const auto& [n, t] : kTypes)
    if (name == n) {
      type = t;
      return true;
    }
  return false;
}

struct PlyProperty {
  std::string name;
  PlyType type;
  bool isList = false;
  PlyType countType;  ///< lists: the type of the item count
};

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;
};

struct PlyHeader {
  PlyEncoding encoding = PlyEncoding::Ascii;
  std::vector<PlyElement> elements;
  std::size_t bodyStart = 0;  ///< offset of the first byte after end_header's newline
  std::size_t bodyLine = 0;   ///< line number of the first body line (ASCII)
};

PlyHeader parsePlyHeader(const std::string& path, const std::string& text) {
  PlyHeader header;
  Tokens tokens(text, 0);
  auto fail = [&](std::size_t line, const std::string& what) {
    throw InputError(path + ":" + std::to_string(line) + ": " + what);
  };
  if (tokens.onLine() != "ply")
    throw InputError(path + ": expected a PLY file starting with \"ply\", got " +
                     quoted(text.substr(0, text.find('\n'))));
  tokens.endLine();
  bool sawFormat = false;
  while (true) {
    if (tokens.atEnd()) throw InputError(path + ": expected \"end_header\" in the PLY header, got the end of the file");
    const std::size_t line = tokens.line();
    const std::string_view keyword = tokens.onLine();
    if (keyword == "end_header") {
      tokens.endLine();
      break;
    }
    if (keyword == "format") {
      const std::string_view encoding = tokens.onLine();
      if (encoding == "ascii")
        header.encoding = PlyEncoding::Ascii;
      else if (encoding == "binary_little_endian")
        header.encoding = PlyEncoding::BinaryLittle;
      else if (encoding == "binary_big_endian")
        header.encoding = PlyEncoding::BinaryBig;
      else
        fail(line, "expected a PLY format ascii, binary_little_endian or binary_big_endian, got " + quoted(encoding));
      sawFormat = true;
    } else if (keyword == "element") {
      PlyElement e;
      e.name = std::string(tokens.onLine());
      const std::string_view count = tokens.onLine();
      const auto [end, error] = std::from_chars(count.data(), count.data() + count.size(), e.count);
      if (e.name.empty() || error != std::errc() || end != count.data() + count.size())
        fail(line, "expected \"element NAME COUNT\", got " + quoted("element " + e.name + " " + std::string(count)));
      header.elements.push_back(std::move(e));
    } else if (keyword == "property") {
      if (header.elements.empty()) fail(line, "expected an element before its properties");
      PlyProperty p;
      std::string_view type = tokens.onLine();
      if (type == "list") {
        p.isList = true;
        const std::string_view countType = tokens.onLine();
        if (!plyTypeNamed(countType, p.countType) || p.countType.isFloat)
          fail(line, "expected an integer PLY type for the list count, got " + quoted(countType));
        type = tokens.onLine();
      }
      if (!plyTypeNamed(type, p.type))
        fail(line, "expected a PLY property type (char, uchar, short, ushort, int, uint, float, double), got " +
                       quoted(type));
      p.name = std::string(tokens.onLine());
      header.elements.back().properties.push_back(std::move(p));
    } else if (keyword != "comment" && keyword != "obj_info" && !keyword.empty()) {
      fail(line, "expected a PLY header line (format, element, property, comment, end_header), got " + quoted(keyword));
    }
    tokens.endLine();
  }
  if (!sawFormat) throw InputError(path + ": expected a \"format\" line in the PLY header");
  header.bodyStart = tokens.position();
  header.bodyLine = tokens.line();
  return header;
}

/// Reads the values of the body, element by element, property by property.
class PlyBody {
 public:
  PlyBody(const std::string& path, const std::string& text, const PlyHeader& header)
      : path_(path), text_(text), encoding_(header.encoding), at_(header.bodyStart), tokens_(text, header.bodyStart) {}

  double read(const PlyType& type) {
    if (encoding_ == PlyEncoding::Ascii) {
      const std::string_view token = tokens_.next();
      double v;
      if (token.empty()) throw InputError(path_ + ": the PLY data ends early (" + context_ + ")");
      if (!parseNumber(token, v))
        throw InputError(path_ + ": expected a number in the PLY data (" + context_ + "), got " + quoted(token));
      return type.isFloat && type.bytes == 4 ? double(float(v)) : v;  // the value the property type holds
    }
    if (at_ + type.bytes > text_.size()) throw InputError(path_ + ": the PLY data ends early (" + context_ + ")");
    unsigned char b[8];
    std::memcpy(b, text_.data() + at_, type.bytes);
    at_ += type.bytes;
    if ((encoding_ == PlyEncoding::BinaryBig) == hostIsLittle()) std::reverse(b, b + type.bytes);
    return decode(b, type);
  }
  /// Where the reader is, for messages: e.g. "vertex 12".
  void setContext(std::string context) { context_ = std::move(context); }

 private:
  static bool hostIsLittle() {
    const std::uint16_t probe = 1;
    return *reinterpret_cast<const unsigned char*>(&probe) == 1;
  }
  static double decode(const unsigned char* b, const PlyType& t) {
    switch (t.bytes) {
      case 1:
        return t.isSigned ? double(static_cast<std::int8_t>(b[0])) : double(b[0]);
      case 2: {
        std::uint16_t u;
        std::memcpy(&u, b, 2);
        return t.isSigned ? double(static_cast<std::int16_t>(u)) : double(u);
      }
      case 4: {
        std::uint32_t u;
        std::memcpy(&u, b, 4);
        if (t.isFloat) {
          float f;
          std::memcpy(&f, &u, 4);
          return f;
        }
        return t.isSigned ? double(static_cast<std::int32_t>(u)) : double(u);
      }
      default: {
        double d;
        std::memcpy(&d, b, 8);
        return d;
      }
    }
  }
  const std::string& path_;
  const std::string& text_;
  PlyEncoding encoding_;
  std::size_t at_;
  Tokens tokens_;
  std::string context_;
};

std::string describeElements(const std::vector<PlyElement>& elements) {
  if (elements.empty()) return "no elements";
  std::string s;
  for (const auto& e : elements) {
    if (!s.empty()) s += "; ";
    s += "element " + e.name + " with ";
    if (e.properties.empty()) s += "no properties";
    for (std::size_t i = 0; i < e.properties.size(); ++i) s += (i ? ", " : "") + e.properties[i].name;
  }
  return s;
}

SeedSet readPly(const std::string& path, const std::string& text) {
  const PlyHeader header = parsePlyHeader(path, text);
  constexpr int kColumnCount = 8;
  static const char* const kColumns[kColumnCount] = {"x",         "y",        "z",        "spacing",
                                                     "dimension", "surface0", "surface1", "surface2"};
  const PlyElement* vertex = nullptr;
  int column[kColumnCount] = {-1, -1, -1, -1, -1, -1, -1, -1};  // where each of kColumns is
  for (const auto& e : header.elements) {
    if (e.name != "vertex") continue;
    vertex = &e;
    for (std::size_t i = 0; i < e.properties.size(); ++i)
      for (int k = 0; k < kColumnCount; ++k)
        if (!e.properties[i].isList && e.properties[i].name == kColumns[k]) column[k] = int(i);
    break;
  }
  if (!vertex || column[0] < 0 || column[1] < 0 || column[2] < 0)
    throw InputError(path + ": expected a PLY vertex element with x, y, z properties, got " +
                     describeElements(header.elements));
  SeedSet seeds;
  seeds.points.resize(vertex->count);
  if (column[3] >= 0) seeds.spacing.resize(vertex->count);
  if (column[4] >= 0) {
    seeds.featureDimension.resize(vertex->count);
    seeds.surfaces.assign(vertex->count, {-1, -1, -1});
  }
  PlyBody body(path, text, header);
  for (const auto& e : header.elements) {
    const bool isVertex = &e == vertex;
    for (std::uint64_t row = 0; row < e.count; ++row) {
      body.setContext(e.name + " " + std::to_string(row));
      for (std::size_t i = 0; i < e.properties.size(); ++i) {
        const PlyProperty& p = e.properties[i];
        if (p.isList) {
          for (double items = body.read(p.countType); items > 0; --items) body.read(p.type);
          continue;
        }
        const double v = body.read(p.type);
        if (!isVertex) continue;
        for (int k = 0; k < 3; ++k)
          if (int(i) == column[k]) {
            if (!std::isfinite(v))
              throw InputError(path + ": vertex " + std::to_string(row) + ": expected finite coordinates, got " +
                               std::to_string(v));
            seeds.points[row][k] = v;
          }
        if (int(i) == column[3]) seeds.spacing[row] = v;
        if (column[4] < 0) continue;
        if (int(i) == column[4]) {
          if (!(v == 0 || v == 1 || v == 2 || v == 3))
            throw InputError(path + ": vertex " + std::to_string(row) +
                             ": expected a dimension 0, 1, 2 or 3, got " + fmt::format("{}", v));
          seeds.featureDimension[row] = std::uint8_t(v);
        }
        for (int k = 0; k < 3; ++k)
          if (int(i) == column[5 + k]) seeds.surfaces[row][k] = int(v);
      }
    }
    if (isVertex) break;  // nothing after the vertices is needed
  }
  // SeedSet's canonical form (as generate() makes it): no trailing entries of no surface.
  const std::array<int, 3> none{-1, -1, -1};
  while (!seeds.surfaces.empty() && seeds.surfaces.back() == none) seeds.surfaces.pop_back();
  return seeds;
}

}  // namespace

SeedSet readSeeds(const std::string& path) {
  const std::string ext = extensionOf(path);
  if (ext != "xyz" && ext != "ply")
    throw InputError(path + ": expected a seed file ending in .xyz or .ply, got \"." + ext + "\"");
  const std::string text = readWholeFile(path);
  return ext == "xyz" ? readXyz(path, text) : readPly(path, text);
}

}  // namespace wellspaced
