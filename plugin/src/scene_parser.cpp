// Scene files: the contract is the scene-format spec (wellspaced-scene/1). Every value is
// checked before any work; messages name the file, the JSON path and what was expected.
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <initializer_list>
#include <optional>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "samples_reader.h"
#include "wellspaced/errors.h"
#include "wellspaced/fields/data_fields.h"
#include "wellspaced/scene.h"

namespace wellspaced {

namespace {

using Json = nlohmann::json;

std::string formatNumber(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  // Prefer the shortest form that reads back exactly.
  for (int precision = 1; precision <= 17; ++precision) {
    char shortBuf[40];
    std::snprintf(shortBuf, sizeof shortBuf, "%.*g", precision, v);
    if (std::strtod(shortBuf, nullptr) == v) return shortBuf;
  }
  return buf;
}

std::string describeValue(const Json& v) {
  switch (v.type()) {
    case Json::value_t::null: return "null";
    case Json::value_t::boolean: return v.get<bool>() ? "true" : "false";
    case Json::value_t::string: return "the string \"" + v.get<std::string>() + "\"";
    case Json::value_t::array: return "an array of " + std::to_string(v.size()) + (v.size() == 1 ? " entry" : " entries");
    case Json::value_t::object: return "an object with " + std::to_string(v.size()) + (v.size() == 1 ? " key" : " keys");
    case Json::value_t::number_integer:
    case Json::value_t::number_unsigned:
    case Json::value_t::number_float: return formatNumber(v.get<double>());
    default: return "an unsupported value";
  }
}

std::string joinKeys(std::initializer_list<const char*> keys) {
  std::string s;
  for (const char* k : keys) s += (s.empty() ? "" : ", ") + std::string(k);
  return s;
}

/// The gap filling modes' names as a message lists them: "one_blocker", "two_blockers" or "off".
std::string quotedGapFillingNames() {
  std::string s;
  for (std::size_t i = 0; i < kGapFillingNames.size(); ++i)
    s += (i == 0 ? "" : i + 1 == kGapFillingNames.size() ? " or " : ", ") + ("\"" + std::string(kGapFillingNames[i].second) + "\"");
  return s;
}

/// A JSON value with its path, raising InputError with that path.
class Node {
 public:
  Node(const Json& value, std::string path, const std::string& file) : v_(value), path_(std::move(path)), file_(file) {}

  const Json& json() const { return v_; }
  const std::string& path() const { return path_; }

  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(file_ + ": " + (path_.empty() ? "/" : path_) + ": " + what);
  }
  [[noreturn]] void expected(const std::string& what) const { fail("expected " + what + ", got " + describeValue(v_)); }

  Node child(const std::string& key) const { return Node(v_.at(key), path_ + "/" + escape(key), file_); }
  Node at(std::size_t i) const { return Node(v_.at(i), path_ + "/" + std::to_string(i), file_); }
  bool has(const char* key) const { return v_.contains(key); }
  [[noreturn]] void missing(const std::string& key) const {
    throw InputError(file_ + ": " + path_ + "/" + escape(key) + ": required key is missing");
  }
  Node required(const char* key) const {
    if (!has(key)) missing(key);
    return child(key);
  }

  void requireObject(std::initializer_list<const char*> allowed) const {
    if (!v_.is_object()) expected("an object with keys " + joinKeys(allowed));
    for (const auto& item : v_.items()) {
      bool known = false;
      for (const char* k : allowed) known = known || item.key() == k;
      if (!known)
        throw InputError(file_ + ": " + path_ + "/" + escape(item.key()) + ": unknown key (expected one of: " +
                         joinKeys(allowed) + ")");
    }
  }

  double number() const {
    if (!v_.is_number()) expected("a number");
    const double d = v_.get<double>();
    if (!std::isfinite(d)) expected("a finite number");
    return d;
  }
  double positive() const {
    const double d = number();
    if (!(d > 0)) expected("a positive number");
    return d;
  }
  double nonNegative() const {
    const double d = number();
    if (!(d >= 0)) expected("a number >= 0");
    return d;
  }
  template <int D>
  Vec<D> vec() const {
    const std::string what = "an array of " + std::to_string(D) + " numbers";
    if (!v_.is_array() || v_.size() != std::size_t(D)) expected(what);
    Vec<D> r;
    for (int i = 0; i < D; ++i) {
      const Node e = at(std::size_t(i));
      if (!e.json().is_number() || !std::isfinite(e.json().get<double>())) e.expected("a finite number");
      r[i] = e.json().get<double>();
    }
    return r;
  }
  std::vector<Node> array(std::size_t minSize, const char* what) const {
    if (!v_.is_array() || v_.size() < minSize)
      expected("an array of at least " + std::to_string(minSize) + " " + what);
    std::vector<Node> r;
    for (std::size_t i = 0; i < v_.size(); ++i) r.push_back(at(i));
    return r;
  }
  /// The single key of a one-key object, checked against the allowed names.
  std::string singleKey(std::initializer_list<const char*> allowed) const {
    if (!v_.is_object() || v_.size() != 1) expected("an object with exactly one key (" + joinKeys(allowed) + ")");
    const std::string key = v_.begin().key();
    for (const char* k : allowed)
      if (key == k) return key;
    throw InputError(file_ + ": " + path_ + "/" + escape(key) + ": unknown key (expected one of: " + joinKeys(allowed) + ")");
  }

 private:
  static std::string escape(const std::string& key) {  // JSON pointer escaping (RFC 6901)
    std::string s;
    for (char c : key) s += c == '~' ? "~0" : c == '/' ? "~1" : std::string(1, c);
    return s;
  }
  const Json& v_;
  std::string path_;
  const std::string& file_;
};

template <int D>
AABB<D> parseBoxExtent(const Node& n) {
  n.requireObject({"min", "max", "center", "size"});
  AABB<D> box;
  if (n.has("min") || n.has("max")) {
    if (n.has("center") || n.has("size")) n.fail("expected either min and max or center and size, got both kinds");
    box.lo = n.required("min").vec<D>();
    const Node maxNode = n.required("max");
    box.hi = maxNode.vec<D>();
    for (int i = 0; i < D; ++i)
      if (!(box.hi[i] > box.lo[i]))
        maxNode.fail("expected every coordinate greater than min's, got " + formatNumber(box.hi[i]) + " <= " +
                     formatNumber(box.lo[i]) + " in coordinate " + std::to_string(i));
  } else {
    const Vec<D> c = n.required("center").vec<D>();
    const Node sizeNode = n.required("size");
    const Vec<D> s = sizeNode.vec<D>();
    for (int i = 0; i < D; ++i) {
      if (!(s[i] > 0)) sizeNode.at(std::size_t(i)).expected("a positive number");
      box.lo[i] = c[i] - 0.5 * s[i];
      box.hi[i] = c[i] + 0.5 * s[i];
    }
  }
  return box;
}

template <int D>
CsgNode<D> parseCsg(const Node& n) {
  const std::string op = n.singleKey({"box", "sphere", "union", "intersection", "difference"});
  const Node body = n.child(op);
  CsgNode<D> node;
  node.path = body.path();
  if (op == "box") {
    node.op = CsgOp::Box;
    node.box = parseBoxExtent<D>(body);
  } else if (op == "sphere") {
    node.op = CsgOp::Sphere;
    body.requireObject({"center", "radius"});
    node.center = body.required("center").vec<D>();
    node.radius = body.required("radius").positive();
  } else {
    node.op = op == "union" ? CsgOp::Union : op == "intersection" ? CsgOp::Intersection : CsgOp::Difference;
    for (const Node& c : body.array(op == "difference" ? 2 : 1, "nodes")) node.children.push_back(parseCsg<D>(c));
  }
  return node;
}

template <int D>
double grading(const Node& body) {
  return body.has("grading") ? body.child("grading").nonNegative() : 1.0;
}

/// What parsing a spacing node needs besides the node itself.
template <int D>
struct SpacingContext {
  std::string folder;                      ///< the scene file's folder: relative file names start there
  AABB<D> domainBox;                       ///< a hessian node's lattice covers it
  std::vector<PlummerTerm>* plummerTerms;  ///< where the plummer terms are collected
};

/// A file named by the scene, relative to the scene file's folder unless absolute.
std::string resolvePath(const std::string& folder, const std::string& name) {
  if (name.empty() || name[0] == '/' || folder.empty()) return name;
  return folder + "/" + name;
}

std::string fileName(const Node& n) {
  if (!n.json().is_string() || n.json().get<std::string>().empty()) n.expected("a file name");
  return n.json().get<std::string>();
}

std::string variableList(int dimension) { return dimension == 3 ? "x, y, z" : "x, y"; }

/// `hessian`: u as an expression (sampled on a lattice over the domain's box) or a .vdb grid.
template <int D>
FieldPtr<D> parseHessian(const Node& body, const SpacingContext<D>& ctx) {
  body.requireObject({"u", "file", "grid", "c", "h_min", "h_max", "grading", "resolution"});
  if (body.has("u") == body.has("file"))
    body.fail(std::string("expected either u (an expression in ") + variableList(D) +
              ") or file (a .vdb grid), got " + (body.has("u") ? "both" : "neither"));
  HessianSpacing spacing;
  spacing.c = body.has("c") ? body.child("c").positive() : 1.0;
  spacing.hMin = body.required("h_min").positive();
  const Node hMax = body.required("h_max");
  spacing.hMax = hMax.positive();
  if (spacing.hMax < spacing.hMin) hMax.expected("a number >= h_min (" + formatNumber(spacing.hMin) + ")");
  spacing.grading = grading<D>(body);
  if (body.has("u")) {
    if (body.has("grid")) body.child("grid").fail("grid names a grid of a .vdb file; this node gives u, not file");
    const Node u = body.child("u");
    if (!u.json().is_string()) u.expected("an expression in " + variableList(D) + " (a string)");
    int resolution = 64;
    if (body.has("resolution")) {
      const Node r = body.child("resolution");
      if (!r.json().is_number_integer() || r.json().get<long>() < 2 || r.json().get<long>() > 1024)
        r.expected("an integer in [2, 1024]");
      resolution = int(r.json().get<long>());
    }
    const std::string expression = u.json().get<std::string>();
    ScalarLattice<D> lattice;
    try {
      lattice = sampleExpression<D>(expression, ctx.domainBox, resolution);
    } catch (const std::invalid_argument& e) {
      u.fail(e.what());
    }
    return makeHessianField<D>(lattice, spacing, "u \"" + expression + "\"");
  }
  if (body.has("resolution"))
    body.child("resolution").fail("resolution applies to u; a .vdb file brings its own voxels");
  const Node file = body.child("file");
  if constexpr (D == 2) {
    file.fail("a .vdb grid is 3D; this scene has dimension 2");
  } else {
    const std::string name = fileName(file);
    std::string gridName;
    if (body.has("grid")) {
      const Node g = body.child("grid");
      if (!g.json().is_string() || g.json().get<std::string>().empty()) g.expected("a grid name");
      gridName = g.json().get<std::string>();
    }
    ScalarLattice<3> lattice;
    try {
      lattice = readVdbScalarGrid(resolvePath(ctx.folder, name), gridName);
    } catch (const InputError& e) {
      file.fail(e.what());
    }
    return makeHessianField<3>(lattice, spacing, "file \"" + name + "\"" + (gridName.empty() ? "" : ", grid \"" + gridName + "\""));
  }
}

/// `samples`: spacing values at scattered points of a CSV or PLY file.
template <int D>
FieldPtr<D> parseSamples(const Node& body, const SpacingContext<D>& ctx) {
  body.requireObject({"file", "grading"});
  const Node file = body.required("file");
  const std::string name = fileName(file);
  const double alpha = grading<D>(body);
  SpacingSamples<D> samples;
  try {
    samples = readSpacingSamples<D>(resolvePath(ctx.folder, name));
  } catch (const InputError& e) {
    file.fail(e.what());
  }
  return makeSamplesField<D>(std::move(samples), alpha, "file \"" + name + "\"");
}

/// @param factor the product of the `scale` factors above n
template <int D>
FieldPtr<D> parseSpacing(const Node& n, const SpacingContext<D>& ctx, double factor) {
  const std::string kind = n.singleKey({"constant", "point", "segment", "sphere", "box", "triangle", "tetrahedron",
                                        "boundary", "plummer", "min", "scale", "hessian", "samples", "feature_size"});
  const Node body = n.child(kind);
  if (kind == "constant") return makeConstantField<D>(body.positive());
  if (kind == "point") {
    body.requireObject({"at", "size", "grading"});
    return makePointFeature<D>(body.required("at").vec<D>(), body.required("size").positive(), grading<D>(body));
  }
  if (kind == "segment") {
    body.requireObject({"from", "to", "size", "grading"});
    return makeSegmentFeature<D>(body.required("from").vec<D>(), body.required("to").vec<D>(),
                                 body.required("size").positive(), grading<D>(body));
  }
  if (kind == "sphere") {
    body.requireObject({"center", "radius", "size", "grading"});
    return makeSphereFeature<D>(body.required("center").vec<D>(), body.required("radius").positive(),
                                body.required("size").positive(), grading<D>(body));
  }
  if (kind == "box") {
    body.requireObject({"min", "max", "size", "grading"});
    AABB<D> box;
    box.lo = body.required("min").vec<D>();
    const Node maxNode = body.required("max");
    box.hi = maxNode.vec<D>();
    for (int i = 0; i < D; ++i)
      if (!(box.hi[i] >= box.lo[i]))
        maxNode.fail("expected no coordinate below min's, got " + formatNumber(box.hi[i]) + " < " +
                     formatNumber(box.lo[i]) + " in coordinate " + std::to_string(i));
    return makeBoxFeature<D>(box, body.required("size").positive(), grading<D>(body));
  }
  if (kind == "triangle" || kind == "tetrahedron") {
    body.requireObject({"vertices", "size", "grading"});
    const Node vertices = body.required("vertices");
    const std::size_t count = kind == "triangle" ? 3 : 4;
    if (!vertices.json().is_array() || vertices.json().size() != count)
      vertices.expected("an array of " + std::to_string(count) + " points");
    if (kind == "triangle") {
      std::array<Vec<D>, 3> v;
      for (std::size_t i = 0; i < 3; ++i) v[i] = vertices.at(i).vec<D>();
      return makeTriangleFeature<D>(v, body.required("size").positive(), grading<D>(body));
    }
    if constexpr (D == 3) {
      std::array<Vec<3>, 4> v;
      for (std::size_t i = 0; i < 4; ++i) v[i] = vertices.at(i).vec<3>();
      return makeTetrahedronFeature(v, body.required("size").positive(), grading<D>(body));
    } else {
      n.fail("tetrahedron is a 3D feature; this scene has dimension 2");
    }
  }
  if (kind == "boundary") {
    body.requireObject({"size", "grading"});
    return makeBoundaryFeature<D>(body.required("size").positive(), grading<D>(body));
  }
  if (kind == "plummer") {
    body.requireObject({"center", "stars", "scale"});
    PlummerTerm term;
    term.path = body.path();
    const Vec<D> center = body.required("center").vec<D>();
    for (int i = 0; i < D; ++i) term.center[i] = center[i];
    term.stars = body.required("stars").positive();
    term.scale = body.has("scale") ? body.child("scale").positive() : 1.0;
    term.factor = factor;
    ctx.plummerTerms->push_back(term);
    return makePlummerField<D>(center, term.stars, term.scale);
  }
  if (kind == "feature_size") {
    if constexpr (D == 3) {
      body.requireObject({"size", "fraction", "grading"});
      const double size = body.required("size").positive();
      double fraction = 0.5;
      if (body.has("fraction")) {
        const Node f = body.child("fraction");
        fraction = f.number();
        if (!(fraction > 0 && fraction <= 1)) f.expected("a number in (0, 1]");
      }
      return makeFeatureSizeField(size, fraction, grading<D>(body));
    } else {
      n.fail("feature_size is a 3D feature; this scene has dimension 2");
    }
  }
  if (kind == "hessian") return parseHessian<D>(body, ctx);
  if (kind == "samples") return parseSamples<D>(body, ctx);
  if (kind == "min") {
    std::vector<FieldPtr<D>> children;
    for (const Node& c : body.array(1, "nodes")) children.push_back(parseSpacing<D>(c, ctx, factor));
    return makeMinField<D>(std::move(children));
  }
  body.requireObject({"by", "field"});
  const double by = body.required("by").positive();
  return makeScaleField<D>(by, parseSpacing<D>(body.required("field"), ctx, factor * by));
}

/// Whether some point of the domain can be found: adaptive search over boxes that may hold one.
template <int D>
bool findsAPoint(const CsgDomain<D>& domain, const AABB<D>& box, int depth) {
  if (box.empty()) return false;
  const BoxClass cls = domain.classify(box);
  if (cls == BoxClass::Outside) return false;
  if (cls == BoxClass::Inside || domain.contains(box.center())) return true;
  if (depth == 0) return false;
  for (int child = 0; child < (1 << D); ++child) {
    AABB<D> sub;
    for (int i = 0; i < D; ++i) {
      const double mid = 0.5 * (box.lo[i] + box.hi[i]);
      sub.lo[i] = (child >> i) & 1 ? mid : box.lo[i];
      sub.hi[i] = (child >> i) & 1 ? box.hi[i] : mid;
    }
    if (findsAPoint(domain, sub, depth - 1)) return true;
  }
  return false;
}

template <int D>
void parseGeometry(const Node& root, Scene& scene, SceneGeometry<D>& geometry) {
  const Node domainNode = root.required("domain");
  geometry.domain = std::make_unique<CsgDomain<D>>(parseCsg<D>(domainNode));
  if (!findsAPoint(*geometry.domain, geometry.domain->bounds(), D == 3 ? 7 : 10))
    domainNode.fail("the CSG expression describes an empty domain (no point of it was found)");
  const auto slash = scene.file.find_last_of('/');
  const SpacingContext<D> ctx{slash == std::string::npos ? "" : scene.file.substr(0, slash),
                              geometry.domain->bounds(), &scene.plummerTerms};
  geometry.spacing = parseSpacing<D>(root.required("spacing"), ctx, 1.0);
}

std::pair<int, int> lineAndColumn(const std::string& text, std::size_t byte) {
  int line = 1, column = 1;
  for (std::size_t i = 0; i < byte && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
  return {line, column};
}

}  // namespace

Scene parseScene(const std::string& text, const std::string& file) {
  Json json;
  try {
    json = Json::parse(text, nullptr, /*allow_exceptions=*/true, /*ignore_comments=*/true);
  } catch (const Json::parse_error& e) {
    // nlohmann reports the byte after the offending token; point at the token itself.
    const std::size_t byte = e.byte > 0 ? e.byte - 1 : 0;
    const auto [line, column] = lineAndColumn(text, byte);
    std::string detail = e.what();
    const auto colon = detail.find(": ", detail.find("parse error"));
    if (colon != std::string::npos) detail = detail.substr(colon + 2);
    throw InputError(file + ":" + std::to_string(line) + ":" + std::to_string(column) + ": not valid JSON: " + detail);
  } catch (const Json::exception& e) {  // e.g. a number too large for a double
    std::string detail = e.what();
    const auto bracket = detail.find("] ");
    if (bracket != std::string::npos) detail = detail.substr(bracket + 2);
    throw InputError(file + ": not valid JSON: " + detail);
  }
  const Node root(json, "", file);
  root.requireObject({"format", "dimension", "domain", "spacing", "generator", "grid"});

  Scene scene;
  scene.file = file;
  if (root.has("format")) {
    const Node f = root.child("format");
    if (!f.json().is_string() || f.json().get<std::string>() != "wellspaced-scene/1")
      f.expected("\"wellspaced-scene/1\"");
  }
  if (root.has("dimension")) {
    const Node d = root.child("dimension");
    if (!d.json().is_number_integer() || (d.json().get<long>() != 2 && d.json().get<long>() != 3))
      d.expected("2 or 3");
    scene.dimension = int(d.json().get<long>());
  }
  if (root.has("generator")) {
    const Node g = root.child("generator");
    g.requireObject({"seed", "beta", "lipschitz", "oversampling", "conform", "boundary_ratio", "gap_filling"});
    if (g.has("seed")) {
      const Node s = g.child("seed");
      if (!s.json().is_number_unsigned()) s.expected("an integer in [0, 2^64)");
      scene.generator.seed = s.json().get<std::uint64_t>();
    }
    if (g.has("beta")) {
      const Node b = g.child("beta");
      const double beta = b.number();
      if (!(beta > 0 && beta < std::sqrt(2.0) - 1)) b.expected("a number in (0, 0.41421356)");
      scene.generator.beta = beta;
    }
    if (g.has("lipschitz")) {
      const Node l = g.child("lipschitz");
      if (l.json() == "scale") scene.generator.lipschitz = LipschitzMode::Scale;
      else if (l.json() == "error") scene.generator.lipschitz = LipschitzMode::Error;
      else l.expected("\"scale\" or \"error\"");
    }
    if (g.has("oversampling")) {
      const Node o = g.child("oversampling");
      if (!o.json().is_number_integer() || o.json().get<long>() < 1 || o.json().get<long>() > 16)
        o.expected("an integer in [1, 16]");
      scene.generator.oversampling = int(o.json().get<long>());
    }
    if (g.has("conform")) {
      const Node c = g.child("conform");
      if (!c.json().is_boolean()) c.expected("true or false");
      scene.generator.conform = c.json().get<bool>();
    }
    if (g.has("boundary_ratio")) {
      const Node r = g.child("boundary_ratio");
      const double ratio = r.number();
      if (!(ratio >= 1)) r.expected("a number >= 1");
      scene.generator.boundaryRatio = ratio;
    }
    if (g.has("gap_filling")) {
      const Node f = g.child("gap_filling");
      const std::optional<GapFilling> mode =
          f.json().is_string() ? gapFillingNamed(f.json().get<std::string>()) : std::nullopt;
      if (!mode) f.expected(quotedGapFillingNames());
      scene.generator.gapFilling = *mode;
    }
  }
  if (root.has("grid")) {
    const Node g = root.child("grid");
    g.requireObject({"voxel_size"});
    if (g.has("voxel_size")) scene.grid.voxelSize = g.child("voxel_size").positive();
  }
  if (scene.dimension == 3)
    parseGeometry<3>(root, scene, scene.geometry3);
  else
    parseGeometry<2>(root, scene, scene.geometry2);
  return scene;
}

Scene loadScene(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot read the file (" + std::strerror(errno) + ")");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw InputError(path + ": cannot read the file (" + std::strerror(errno) + ")");
  return parseScene(text.str(), path);
}

}  // namespace wellspaced
