#include <teleop/mcap/ros2msg.hpp>

#include <cctype>
#include <functional>
#include <set>

namespace teleop::mcap {

namespace {

/// Identifiers, numbers, "::" and single punctuation; comments, annotations and preprocessor
/// lines removed.
std::vector<std::string> Tokenise(const std::string& text) {
  std::vector<std::string> tokens;
  std::size_t i = 0;
  const std::size_t n = text.size();
  while (i < n) {
    const char c = text[i];
    if (std::isspace(static_cast<unsigned char>(c))) {
      ++i;
    } else if (c == '/' && i + 1 < n && text[i + 1] == '/') {
      while (i < n && text[i] != '\n') ++i;
    } else if (c == '/' && i + 1 < n && text[i + 1] == '*') {
      const std::size_t end = text.find("*/", i + 2);
      i = end == std::string::npos ? n : end + 2;
    } else if (c == '#') {
      while (i < n && text[i] != '\n') ++i;
    } else if (c == '@') {
      // @annotation or @annotation(...)
      ++i;
      while (i < n && (std::isalnum(static_cast<unsigned char>(text[i])) || text[i] == '_')) ++i;
      if (i < n && text[i] == '(') {
        int depth = 0;
        for (; i < n; ++i) {
          if (text[i] == '(') ++depth;
          if (text[i] == ')' && --depth == 0) {
            ++i;
            break;
          }
        }
      }
    } else if (std::isalnum(static_cast<unsigned char>(c)) || c == '_') {
      std::size_t j = i;
      while (j < n && (std::isalnum(static_cast<unsigned char>(text[j])) || text[j] == '_')) ++j;
      tokens.push_back(text.substr(i, j - i));
      i = j;
    } else if (c == ':' && i + 1 < n && text[i + 1] == ':') {
      tokens.emplace_back("::");
      i += 2;
    } else {
      tokens.emplace_back(1, c);
      ++i;
    }
  }
  return tokens;
}

std::string Join(const std::vector<std::string>& parts, const std::string& sep) {
  std::string out;
  for (std::size_t i = 0; i < parts.size(); ++i) out += (i ? sep : "") + parts[i];
  return out;
}

class IdlParser {
 public:
  IdlParser(std::vector<std::string> tokens, std::string file)
      : t_(std::move(tokens)), file_(std::move(file)) {}

  std::vector<MsgStruct> Run() {
    while (i_ < t_.size()) Definition();
    return std::move(out_);
  }

 private:
  [[noreturn]] void Fail(const std::string& expected) const {
    throw IdlError(file_ + ": expected " + expected + ", found '" +
                   (i_ < t_.size() ? t_[i_] : std::string("end of file")) + "' (token " +
                   std::to_string(i_) + ")");
  }
  const std::string& Peek() const {
    static const std::string end;
    return i_ < t_.size() ? t_[i_] : end;
  }
  std::string Next(const std::string& expected) {
    if (i_ >= t_.size()) Fail(expected);
    return t_[i_++];
  }
  void Expect(const std::string& token) {
    if (Peek() != token) Fail("'" + token + "'");
    ++i_;
  }

  void Definition() {
    const std::string& word = Peek();
    if (word == "module") {
      ++i_;
      modules_.push_back(Next("a module name"));
      Expect("{");
      while (Peek() != "}") {
        if (i_ >= t_.size()) Fail("'}' closing module " + modules_.back());
        Definition();
      }
      Expect("}");
      Expect(";");
      modules_.pop_back();
    } else if (word == "struct") {
      ++i_;
      Struct();
    } else if (word == ";") {
      ++i_;
    } else {
      Fail("module or struct (enums, unions, typedefs and constants are not supported)");
    }
  }

  void Struct() {
    MsgStruct s;
    const std::string name = Next("a struct name");
    std::vector<std::string> path = modules_;
    if (path.size() != 2 || path[1] != "msg") {
      throw IdlError(file_ + ": struct " + name + " expected in module <pkg>::msg, found in '" +
                     Join(path, "::") + "'");
    }
    s.full_name = path[0] + "/msg/" + name;
    Expect("{");
    while (Peek() != "}") {
      if (i_ >= t_.size()) Fail("'}' closing struct " + name);
      Field(s);
    }
    Expect("}");
    Expect(";");
    out_.push_back(std::move(s));
  }

  /// A type: primitive (possibly multi-word), string<N>, sequence<T[,N]>, or a scoped name.
  MsgField Type() {
    MsgField f;
    std::string w = Next("a type");
    if (w == "unsigned") {
      const std::string base = Next("short, long or long long after unsigned");
      if (base == "short") {
        f.type = "uint16";
      } else if (base == "long") {
        if (Peek() == "long") {
          ++i_;
          f.type = "uint64";
        } else {
          f.type = "uint32";
        }
      } else {
        --i_;
        Fail("short or long after unsigned");
      }
    } else if (w == "long") {
      if (Peek() == "long") {
        ++i_;
        f.type = "int64";
      } else if (Peek() == "double") {
        --i_;
        Fail("a type other than long double (no ros2msg equivalent)");
      } else {
        f.type = "int32";
      }
    } else if (w == "short") {
      f.type = "int16";
    } else if (w == "boolean") {
      f.type = "bool";
    } else if (w == "octet") {
      f.type = "uint8";
    } else if (w == "char") {
      f.type = "char";
    } else if (w == "float") {
      f.type = "float32";
    } else if (w == "double") {
      f.type = "float64";
    } else if (w == "int8" || w == "uint8" || w == "int16" || w == "uint16" || w == "int32" ||
               w == "uint32" || w == "int64" || w == "uint64") {
      f.type = w;
    } else if (w == "string" || w == "wstring") {
      f.type = w;
      if (Peek() == "<") {
        ++i_;
        f.type += "<=" + Next("a string bound");
        Expect(">");
      }
    } else if (w == "sequence") {
      Expect("<");
      MsgField inner = Type();
      if (!inner.array.empty()) Fail("a sequence of a non-sequence type");
      f = inner;
      if (Peek() == ",") {
        ++i_;
        f.array = "[<=" + Next("a sequence bound") + "]";
      } else {
        f.array = "[]";
      }
      Expect(">");
    } else {
      // A scoped struct name: a::msg::X (or X in the current module).
      std::vector<std::string> parts{w};
      while (Peek() == "::") {
        ++i_;
        parts.push_back(Next("a name after ::"));
      }
      if (parts.size() == 1) {
        parts.insert(parts.begin(), modules_.begin(), modules_.end());
      }
      if (parts.size() != 3 || parts[1] != "msg") {
        --i_;
        Fail("a primitive type or a struct <pkg>::msg::<Name>");
      }
      f.type = parts[0] + "/" + parts[2];
      f.dependency = parts[0] + "/msg/" + parts[2];
    }
    return f;
  }

  void Field(MsgStruct& s) {
    MsgField f = Type();
    f.name = Next("a field name");
    if (Peek() == "[") {
      if (!f.array.empty()) Fail("';' (arrays of sequences have no ros2msg form)");
      ++i_;
      f.array = "[" + Next("an array size") + "]";
      Expect("]");
      if (Peek() == "[") Fail("';' (multi-dimensional arrays have no ros2msg form)");
    }
    Expect(";");
    s.fields.push_back(std::move(f));
  }

  std::vector<std::string> t_;
  std::string file_;
  std::size_t i_ = 0;
  std::vector<std::string> modules_;
  std::vector<MsgStruct> out_;
};

}  // namespace

std::vector<MsgStruct> ParseIdl(const std::string& idl, const std::string& file) {
  return IdlParser(Tokenise(idl), file).Run();
}

std::string Ros2MsgSchema(const std::string& root, const std::vector<MsgStruct>& structs) {
  auto find = [&](const std::string& name) -> const MsgStruct& {
    for (const MsgStruct& s : structs) {
      if (s.full_name == name) return s;
    }
    throw IdlError("ros2msg schema: no IDL struct " + name + " (expected one of the idl/ files)");
  };
  auto text = [](const MsgStruct& s) {
    std::string out;
    for (const MsgField& f : s.fields) out += f.type + f.array + " " + f.name + "\n";
    return out;
  };
  std::string out = text(find(root));
  // Dependencies in first-use order, depth first, each once.
  std::vector<std::string> order;
  std::set<std::string> seen{root};
  std::function<void(const MsgStruct&)> visit = [&](const MsgStruct& s) {
    for (const MsgField& f : s.fields) {
      if (f.dependency.empty() || !seen.insert(f.dependency).second) continue;
      order.push_back(f.dependency);
      visit(find(f.dependency));
    }
  };
  visit(find(root));
  for (const std::string& dep : order) {
    out += std::string(80, '=') + "\nMSG: " + dep + "\n" + text(find(dep));
  }
  return out;
}

const std::vector<MsgStruct>& ProjectStructs() {
  static const std::vector<MsgStruct> structs = [] {
    std::vector<MsgStruct> all;
    for (const auto& [file, text] : ProjectIdl()) {
      for (MsgStruct& s : ParseIdl(text, file)) all.push_back(std::move(s));
    }
    return all;
  }();
  return structs;
}

}  // namespace teleop::mcap
