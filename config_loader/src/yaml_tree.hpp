#pragma once
// Reading YAML into the sections' tables (sections.hpp): one value by its member's type, a tree
// of sections by their dotted paths with the unknown keys reported, and the duplicated keys that
// yaml-cpp would silently drop. Private to config_loader.

#include "sections.hpp"

#include <yaml-cpp/yaml.h>

#include <map>
#include <set>
#include <string>
#include <variant>
#include <vector>

namespace teleop::config::yaml_tree {

using core::Vec3;

/// "null", "'text'", "a list of 3", "a mapping": a value as messages show it.
inline std::string Describe(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Null:
      return "null";
    case YAML::NodeType::Scalar:
      return "'" + node.Scalar() + "'";
    case YAML::NodeType::Sequence:
      return "a list of " + std::to_string(node.size());
    case YAML::NodeType::Map:
      return "a mapping";
    default:
      return "nothing";
  }
}

inline std::string ScalarOr(const YAML::Node& node) {
  return node.IsScalar() ? node.Scalar() : Describe(node);
}

// ---- reading one value: false when the YAML value has the wrong type ---------------------------

inline bool ReadVec3(const YAML::Node& value, Vec3& out) {
  if (!value.IsSequence() || value.size() != 3) return false;
  try {
    for (int i = 0; i < 3; ++i) out[i] = value[i].as<double>();
  } catch (const YAML::Exception&) {
    return false;
  }
  return true;
}

template <class S>
using Field = schema::Field<S>;

/// Reads `value` into `out` or records "key: expected <type>, found <value>".
class ValueReader {
 public:
  ValueReader(std::vector<std::string>& problems) : problems_(problems) {}

  template <class S>
  void Read(const YAML::Node& value, const std::string& key, const Field<S>& f, double& out) {
    try {
      if (!value.IsScalar()) throw YAML::Exception(YAML::Mark(), "");
      out = value.as<double>();
    } catch (const YAML::Exception&) {
      Bad(key, "a number", value);
    }
    (void)f;
  }
  template <class S>
  void Read(const YAML::Node& value, const std::string& key, const Field<S>&, int& out) {
    try {
      if (!value.IsScalar()) throw YAML::Exception(YAML::Mark(), "");
      out = value.as<int>();
    } catch (const YAML::Exception&) {
      Bad(key, "an integer", value);
    }
  }
  template <class S>
  void Read(const YAML::Node& value, const std::string& key, const Field<S>&, bool& out) {
    try {
      if (!value.IsScalar()) throw YAML::Exception(YAML::Mark(), "");
      out = value.as<bool>();
    } catch (const YAML::Exception&) {
      Bad(key, "true or false", value);
    }
  }
  template <class S>
  void Read(const YAML::Node& value, const std::string& key, const Field<S>&, std::string& out) {
    if (!value.IsScalar()) return Bad(key, "a string", value);
    out = value.Scalar();
  }
  template <class S>
  void Read(const YAML::Node& value, const std::string& key, const Field<S>& f, Vec3& out) {
    if (f.broadcast && value.IsScalar()) {
      try {
        out = Vec3::Constant(value.as<double>());
      } catch (const YAML::Exception&) {
        Bad(key, "a number or a list of 3 numbers [x, y, z]", value);
      }
      return;
    }
    if (!ReadVec3(value, out)) Bad(key, "a list of 3 numbers [x, y, z]", value);
  }
  template <class S>
  void Read(const YAML::Node& value, const std::string& key, const Field<S>&,
            std::vector<double>& out) {
    try {
      if (!value.IsSequence()) throw YAML::Exception(YAML::Mark(), "");
      out = value.as<std::vector<double>>();
    } catch (const YAML::Exception&) {
      Bad(key, "a list of numbers", value);
    }
  }
  template <class S>
  void Read(const YAML::Node& value, const std::string& key, const Field<S>&,
            std::vector<Vec3>& out) {
    if (!value.IsSequence()) return Bad(key, "a list of points [x, y, z]", value);
    out.clear();
    for (std::size_t i = 0; i < value.size(); ++i) {
      Vec3 point;
      if (!ReadVec3(value[i], point)) {
        Bad(key + "[" + std::to_string(i) + "]", "a list of 3 numbers [x, y, z]", value[i]);
        continue;
      }
      out.push_back(point);
    }
  }
  template <class S>
  void Read(const YAML::Node& value, const std::string& key, const Field<S>& f,
            core::FixtureKind& out) {
    if (!value.IsScalar() || !core::ParseFixtureKind(value.Scalar(), out)) {
      Bad(key, sections::OneOf(f.choices), value);
    }
  }
  template <class S>
  void Read(const YAML::Node& value, const std::string& key, const Field<S>& f,
            core::CurveKind& out) {
    if (!value.IsScalar() || !core::ParseCurveKind(value.Scalar(), out)) {
      Bad(key, sections::OneOf(f.choices), value);
    }
  }
  template <class S>
  void Read(const YAML::Node& value, const std::string& key, const Field<S>& f,
            core::SpeedKind& out) {
    if (!value.IsScalar() || !core::ParseSpeedKind(value.Scalar(), out)) {
      Bad(key, sections::OneOf(f.choices), value);
    }
  }
  template <class S>
  void Read(const YAML::Node& value, const std::string& key, const Field<S>&, schema::Clutch& out) {
    if (!value.IsSequence()) {
      return Bad(key, "a list of [press, release] pairs in s", value);
    }
    out.clear();
    for (std::size_t i = 0; i < value.size(); ++i) {
      try {
        const std::vector<double> pair = value[i].as<std::vector<double>>();
        if (pair.size() != 2) throw YAML::Exception(YAML::Mark(), "");
        out.push_back({pair[0], pair[1]});
      } catch (const YAML::Exception&) {
        Bad(key + "[" + std::to_string(i) + "]", "[press, release] in s", value[i]);
      }
    }
  }

 private:
  void Bad(const std::string& key, const std::string& expected, const YAML::Node& value) {
    problems_.push_back(key + ": expected " + expected + ", found " + Describe(value));
  }
  std::vector<std::string>& problems_;
};

// ---- reading a tree of sections ---------------------------------------------------------------

/// Reads the sections of one YAML mapping (the document, or one `slaves` entry) by their dotted
/// paths, remembers which keys each mapping may hold, and reports the others as unknown.
class TreeReader {
 public:
  TreeReader(YAML::Node root, std::string prefix, std::vector<std::string>& problems)
      : root_(std::move(root)),
        prefix_(std::move(prefix)),
        problems_(problems),
        values_(problems) {}

  /// Reads every key of `table` present in the mapping at `path` into `out`.
  template <class S>
  void operator()(const std::string& path, const schema::Table<S>& table, S& out) {
    YAML::Node node;
    const bool present = MapAt(path, node);
    for (const auto& f : table) {
      known_[path].insert(f.key);
      if (!present) continue;
      const YAML::Node& map = node;
      const YAML::Node value = map[f.key];  // const lookup: never inserts the key.
      if (!value.IsDefined()) continue;
      std::visit([&](auto member) { values_.Read(value, Key(path, f.key), f, out.*member); },
                 f.member);
    }
  }

  /// Reads `old_key` of the mapping at `path` as `new_key` of `table` (a renamed key).
  template <class S>
  void Alias(const std::string& path, const std::string& old_key, const std::string& new_key,
             const schema::Table<S>& table, S& out) {
    known_[path].insert(old_key);
    YAML::Node node;
    if (!MapAt(path, node)) return;
    const YAML::Node& map = node;
    const YAML::Node value = map[old_key];
    if (!value.IsDefined()) return;
    if (map[new_key].IsDefined()) {
      problems_.push_back(Key(path, old_key) + ": expected only " + new_key + " (its new name), " +
                          "found both");
      return;
    }
    for (const auto& f : table) {
      if (f.key != new_key) continue;
      std::visit([&](auto member) { values_.Read(value, Key(path, old_key), f, out.*member); },
                 f.member);
    }
  }

  /// The value at `key` of the mapping at `path` (undefined when absent); `key` becomes known.
  YAML::Node Take(const std::string& path, const std::string& key) {
    known_[path].insert(key);
    YAML::Node node;
    if (!MapAt(path, node)) return YAML::Node(YAML::NodeType::Undefined);
    const YAML::Node& map = node;
    const YAML::Node value = map[key];
    if (!value.IsDefined()) return YAML::Node(YAML::NodeType::Undefined);
    YAML::Node result;
    result.reset(value);
    return result;
  }

  /// True when the mapping at `path` is given (and is a mapping).
  bool Present(const std::string& path) {
    YAML::Node node;
    return MapAt(path, node);
  }

  /// Reports the keys no table asked for.
  void ReportUnknownKeys() {
    std::vector<std::string> paths;
    for (const auto& entry : known_) paths.push_back(entry.first);
    for (const auto& path : paths) {
      YAML::Node node;
      if (!MapAt(path, node)) continue;
      const std::set<std::string>& known = known_[path];
      for (const auto& item : node) {
        const std::string key = ScalarOr(item.first);
        if (known.count(key)) continue;
        std::string list;
        for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
        problems_.push_back(Key(path, key) + ": unknown key; expected one of: " + list);
      }
    }
  }

  std::string Key(const std::string& path, const std::string& key = "") const {
    std::string full = prefix_;
    for (const std::string& part : {path, key}) {
      if (part.empty()) continue;
      full += (full.empty() ? "" : ".") + part;
    }
    return full;
  }

 private:
  // The mapping at `path` into `out`: false when absent, null or not a mapping (reported once).
  bool MapAt(const std::string& path, YAML::Node& out) {
    known_[path];
    YAML::Node found;
    if (path.empty()) {
      found.reset(root_);
    } else {
      const std::size_t dot = path.find_last_of('.');
      const std::string parent = dot == std::string::npos ? "" : path.substr(0, dot);
      const std::string leaf = dot == std::string::npos ? path : path.substr(dot + 1);
      known_[parent].insert(leaf);
      YAML::Node parent_node;
      if (!MapAt(parent, parent_node)) return false;
      const YAML::Node& map = parent_node;
      const YAML::Node child = map[leaf];  // const lookup: never inserts the key.
      if (!child.IsDefined()) return false;
      found.reset(child);
    }
    if (!found.IsDefined() || found.IsNull()) return false;
    if (!found.IsMap()) {
      if (reported_.insert(path).second) {
        const std::string key = Key(path);
        problems_.push_back((key.empty() ? std::string("document") : key) +
                            ": expected a mapping, found " + Describe(found));
      }
      return false;
    }
    out.reset(found);
    return true;
  }

  YAML::Node root_;
  std::string prefix_;
  std::vector<std::string>& problems_;
  ValueReader values_;
  std::map<std::string, std::set<std::string>> known_;  // path -> keys it may hold.
  std::set<std::string> reported_;
};

// ---- duplicated keys (yaml-cpp keeps them all in a mapping; a lookup sees the first) -----------

/// Every key given twice in one mapping, anywhere under `node`, with both lines.
inline void FindDuplicates(const YAML::Node& node, const std::string& path,
                           std::vector<std::string>& problems) {
  if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i) {
      FindDuplicates(node[i], path + "[" + std::to_string(i) + "]", problems);
    }
    return;
  }
  if (!node.IsMap()) return;
  std::map<std::string, YAML::Mark> seen;
  for (const auto& item : node) {
    const std::string key = ScalarOr(item.first);
    const std::string full = path.empty() ? key : path + "." + key;
    const YAML::Mark mark = item.first.Mark();
    const auto [first, inserted] = seen.emplace(key, mark);
    if (!inserted) {
      const bool section = item.second.IsMap();
      problems.push_back(full + ": line " + std::to_string(mark.line + 1) + ": duplicated " +
                         (section ? "section" : "key") + " (first at line " +
                         std::to_string(first->second.line + 1) +
                         "); expected each key once in a mapping (merge the two)");
      continue;
    }
    FindDuplicates(item.second, full, problems);
  }
}

}  // namespace teleop::config::yaml_tree
