// yaml-cpp-lite: nodes, conversions and a block/flow YAML subset parser (see yaml.h).
#include "yaml-cpp/yaml.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <istream>
#include <iterator>

namespace YAML {

namespace detail {

struct Data {
  NodeType::value type = NodeType::Null;
  std::string scalar;
  std::string tag;
  YAML::Mark mark;
  std::vector<Node> seq;
  std::vector<std::pair<Node, Node>> map;  // insertion order; duplicates kept, as yaml-cpp
};

struct Holder {
  std::shared_ptr<Data> data;
};

namespace {
std::shared_ptr<Holder> fresh(NodeType::value type) {
  auto d = std::make_shared<Data>();
  d->type = type;
  return std::make_shared<Holder>(Holder{std::move(d)});
}
}  // namespace

}  // namespace detail

std::string Exception::build_what(const YAML::Mark& m, const std::string& msg) {
  if (m.is_null()) return msg;
  return "yaml-cpp: error at line " + std::to_string(m.line + 1) + ", column " +
         std::to_string(m.column + 1) + ": " + msg;
}

// ---- Node -------------------------------------------------------------------------------------

Node::Node() : holder_(detail::fresh(NodeType::Null)) {}
Node::Node(NodeType::value type) : holder_(detail::fresh(type)) {}
Node::Node(const std::string& scalar) : holder_(detail::fresh(NodeType::Scalar)) {
  holder_->data->scalar = scalar;
  holder_->data->tag = "?";
}
Node::~Node() = default;

Node& Node::operator=(const Node& rhs) {
  if (is(rhs)) return *this;
  holder_->data = rhs.holder_->data;
  return *this;
}

NodeType::value Node::Type() const {
  return holder_->data->type;
}

const std::string& Node::Scalar() const {
  static const std::string kEmpty;
  return IsScalar() ? holder_->data->scalar : kEmpty;
}

const std::string& Node::Tag() const {
  return holder_->data->tag;
}

Mark Node::Mark() const {
  return holder_->data->mark;
}

std::size_t Node::size() const {
  const auto& d = *holder_->data;
  if (d.type == NodeType::Sequence) {
    return static_cast<std::size_t>(
        std::count_if(d.seq.begin(), d.seq.end(), [](const Node& n) { return n.IsDefined(); }));
  }
  if (d.type == NodeType::Map) {
    return static_cast<std::size_t>(std::count_if(
        d.map.begin(), d.map.end(), [](const auto& kv) { return kv.second.IsDefined(); }));
  }
  return 0;
}

std::string Node::describe_key_for_invalid() const {
  return {};
}

const Node Node::operator[](const std::string& key) const {
  const auto& d = *holder_->data;
  if (d.type == NodeType::Scalar) throw BadSubscript(d.mark, key);
  if (d.type == NodeType::Map) {
    for (const auto& [k, v] : d.map) {
      if (v.IsDefined() && k.IsScalar() && k.Scalar() == key) return v;
    }
  }
  return Node(NodeType::Undefined);
}

Node Node::operator[](const std::string& key) {
  auto& d = *holder_->data;
  if (d.type == NodeType::Scalar) throw BadSubscript(d.mark, key);
  if (d.type == NodeType::Sequence) {
    // yaml-cpp turns a sequence indexed by a key into a map of index -> element.
    std::vector<std::pair<Node, Node>> m;
    for (std::size_t i = 0; i < d.seq.size(); ++i)
      m.emplace_back(Node(std::to_string(i)), d.seq[i]);
    d.seq.clear();
    d.map = std::move(m);
  }
  if (d.type != NodeType::Map) {
    d.type = NodeType::Map;
    d.scalar.clear();
  }
  d.type = NodeType::Map;
  for (auto& [k, v] : d.map) {
    if (k.IsScalar() && k.Scalar() == key) return v;
  }
  d.map.emplace_back(Node(key), Node(NodeType::Undefined));  // appears once assigned
  return d.map.back().second;
}

Node Node::at_index(long long i) const {
  const auto& d = *holder_->data;
  if (d.type == NodeType::Scalar) throw BadSubscript(d.mark, std::to_string(i));
  if (d.type == NodeType::Map) return (*this)[std::to_string(i)];
  if (d.type != NodeType::Sequence || i < 0) return Node(NodeType::Undefined);
  long long seen = 0;
  for (const auto& n : d.seq) {
    if (!n.IsDefined()) continue;
    if (seen++ == i) return n;
  }
  return Node(NodeType::Undefined);
}

Node Node::at_index_mut(long long i) {
  auto& d = *holder_->data;
  if (d.type == NodeType::Scalar) throw BadSubscript(d.mark, std::to_string(i));
  if (d.type == NodeType::Sequence && i >= 0) {
    if (static_cast<std::size_t>(i) < d.seq.size()) return d.seq[static_cast<std::size_t>(i)];
    if (static_cast<std::size_t>(i) == d.seq.size()) {
      d.seq.emplace_back(NodeType::Undefined);
      return d.seq.back();
    }
  }
  return (*this)[std::to_string(i)];
}

void Node::push_back(const Node& item) {
  auto& d = *holder_->data;
  if (d.type == NodeType::Null || d.type == NodeType::Undefined) d.type = NodeType::Sequence;
  if (d.type != NodeType::Sequence) {
    throw RepresentationException(d.mark, "appending to a non-sequence");
  }
  Node slot(NodeType::Undefined);
  slot = item;
  d.seq.push_back(slot);
}

void Node::reset(const Node& rhs) {
  holder_ = rhs.holder_;
}

Node Node::make(NodeType::value type, std::string scalar, std::string tag, YAML::Mark mark) {
  Node n(type);
  n.holder_->data->scalar = std::move(scalar);
  n.holder_->data->tag = std::move(tag);
  n.holder_->data->mark = mark;
  return n;
}

void Node::append_pair(const Node& key, const Node& value) {
  holder_->data->map.emplace_back(key, value);
}

const_iterator Node::begin() const {
  return const_iterator(holder_->data, 0);
}

const_iterator Node::end() const {
  const auto& d = *holder_->data;
  std::size_t n = 0;
  if (d.type == NodeType::Sequence) n = d.seq.size();
  if (d.type == NodeType::Map) n = d.map.size();
  return const_iterator(holder_->data, n);
}

void const_iterator::settle() {
  if (!data_) return;
  if (data_->type == NodeType::Sequence) {
    while (i_ < data_->seq.size() && !data_->seq[i_].IsDefined()) ++i_;
    cur_ = i_ < data_->seq.size() ? iterator_value(data_->seq[i_]) : iterator_value();
  } else if (data_->type == NodeType::Map) {
    while (i_ < data_->map.size() && !data_->map[i_].second.IsDefined()) ++i_;
    cur_ = i_ < data_->map.size() ? iterator_value(data_->map[i_].first, data_->map[i_].second)
                                  : iterator_value();
  } else {
    i_ = 0;
    cur_ = iterator_value();
  }
}

// ---- conversions (yaml-cpp 0.7's convert<T>) --------------------------------------------------

namespace detail {

bool decode(const Node& n, std::string& out) {
  if (n.IsNull()) {
    out = "null";
    return true;
  }
  if (!n.IsScalar()) return false;
  out = n.Scalar();
  return true;
}

bool decode(const Node& n, bool& out) {
  if (!n.IsScalar()) return false;
  static constexpr std::array<std::pair<const char*, const char*>, 4> kNames{
      {{"y", "n"}, {"yes", "no"}, {"true", "false"}, {"on", "off"}}};
  const std::string& s = n.Scalar();
  // yaml-cpp accepts all lower, all upper, or the first letter upper.
  const auto same = [&](const std::string& word) {
    if (s.size() != word.size()) return false;
    std::string lower = s;
    std::transform(lower.begin(), lower.end(), lower.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (lower != word) return false;
    std::string upper = word;
    std::transform(upper.begin(), upper.end(), upper.begin(),
                   [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
    std::string first = word;
    first[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(first[0])));
    return s == word || s == upper || s == first;
  };
  for (const auto& [t, f] : kNames) {
    if (same(t)) {
      out = true;
      return true;
    }
    if (same(f)) {
      out = false;
      return true;
    }
  }
  return false;
}

namespace {

template <class T>
bool stream_decode(const Node& n, T& out) {
  if (!n.IsScalar()) return false;
  const std::string& input = n.Scalar();
  std::stringstream stream(input);
  stream.unsetf(std::ios::dec);  // as yaml-cpp: 0x.. hex and 0.. octal for integers
  if (std::is_unsigned_v<T> && stream.peek() == '-') return false;
  if ((stream >> std::noskipws >> out) && (stream >> std::ws).eof()) return true;
  if constexpr (std::is_floating_point_v<T>) {
    if (input == ".inf" || input == ".Inf" || input == ".INF" || input == "+.inf" ||
        input == "+.Inf" || input == "+.INF") {
      out = std::numeric_limits<T>::infinity();
      return true;
    }
    if (input == "-.inf" || input == "-.Inf" || input == "-.INF") {
      out = -std::numeric_limits<T>::infinity();
      return true;
    }
    if (input == ".nan" || input == ".NaN" || input == ".NAN") {
      out = std::numeric_limits<T>::quiet_NaN();
      return true;
    }
  }
  return false;
}

}  // namespace

bool decode(const Node& n, double& out) {
  return stream_decode(n, out);
}
bool decode(const Node& n, float& out) {
  return stream_decode(n, out);
}
bool decode(const Node& n, long long& out) {
  return stream_decode(n, out);
}
bool decode(const Node& n, unsigned long long& out) {
  return stream_decode(n, out);
}

}  // namespace detail

// ---- parser -----------------------------------------------------------------------------------

namespace {

struct Line {
  int no = 0;        // 0-based line number in the input
  int indent = 0;    // column of the first character of text
  std::string text;  // comment stripped, right-trimmed
};

[[noreturn]] void parse_error(int line, int column, int pos, const std::string& msg) {
  YAML::Mark m;
  m.line = line;
  m.column = column;
  m.pos = pos;
  throw ParserException(m, msg);
}

class Parser {
 public:
  explicit Parser(const std::string& input) { split(input); }

  Node document() {
    // Directives, then an optional "---"; the document ends at the next "---" or "...".
    std::size_t i = 0;
    while (i < raw_.size() && raw_[i].text.rfind('%', 0) == 0 && raw_[i].indent == 0) ++i;
    if (i < raw_.size() && is_marker(raw_[i], "---")) {
      if (raw_[i].text.size() > 3) {
        // "--- value": the document is that inline node.
        Line l = raw_[i];
        const auto off = l.text.find_first_not_of(' ', 3);
        l.indent += static_cast<int>(off);
        l.text = l.text.substr(off);
        raw_[i] = l;
      } else {
        ++i;
      }
    }
    for (std::size_t j = i; j < raw_.size(); ++j) {
      if (j > i && (is_marker(raw_[j], "---") || is_marker(raw_[j], "..."))) break;
      if (j == i && is_marker(raw_[j], "...")) break;
      lines_.push_back(raw_[j]);
    }
    if (lines_.empty()) return Node();
    std::size_t idx = 0;
    Node n = block(idx, lines_[0].indent);
    if (idx < lines_.size()) {
      const Line& l = lines_[idx];
      parse_error(l.no, l.indent, pos(l.no, l.indent),
                  l.indent > lines_[0].indent ? "bad indentation" : "end of map not found");
    }
    return n;
  }

 private:
  static bool is_marker(const Line& l, const char* m) {
    return l.indent == 0 && l.text.rfind(m, 0) == 0 && (l.text.size() == 3 || l.text[3] == ' ');
  }

  int pos(int line, int col) const {
    return line < static_cast<int>(starts_.size()) ? starts_[static_cast<std::size_t>(line)] + col
                                                   : col;
  }

  void split(const std::string& input) {
    int no = 0;
    std::size_t start = 0;
    while (start <= input.size()) {
      auto end = input.find('\n', start);
      if (end == std::string::npos) end = input.size();
      std::string s = input.substr(start, end - start);
      if (!s.empty() && s.back() == '\r') s.pop_back();
      starts_.push_back(static_cast<int>(start));
      add_line(no, s);
      ++no;
      if (end == input.size()) break;
      start = end + 1;
    }
  }

  void add_line(int no, const std::string& s) {
    std::size_t i = 0;
    while (i < s.size() && s[i] == ' ') ++i;
    if (i < s.size() && s[i] == '\t') {
      // A tab may separate tokens but never indent (YAML 1.2, 6.1).
      const auto rest = s.find_first_not_of(" \t");
      if (rest != std::string::npos && s[rest] != '#') {
        parse_error(no, static_cast<int>(i), pos(no, static_cast<int>(i)),
                    "tab character used for indentation");
      }
      return;
    }
    // Strip a comment: '#' at the start or after whitespace, outside quotes.
    char quote = 0;
    std::size_t cut = s.size();
    for (std::size_t j = i; j < s.size(); ++j) {
      const char c = s[j];
      if (quote != 0) {
        if (quote == '"' && c == '\\') {
          ++j;
        } else if (c == quote) {
          if (quote == '\'' && j + 1 < s.size() && s[j + 1] == '\'') {
            ++j;
          } else {
            quote = 0;
          }
        }
        continue;
      }
      if ((c == '"' || c == '\'') && (j == i || is_quote_start(s, j))) {
        quote = c;
      } else if (c == '#' && (j == i || s[j - 1] == ' ' || s[j - 1] == '\t')) {
        cut = j;
        break;
      }
    }
    std::string text = s.substr(i, cut - i);
    while (!text.empty() && (text.back() == ' ' || text.back() == '\t')) text.pop_back();
    if (text.empty()) return;
    raw_.push_back({no, static_cast<int>(i), text});
  }

  // A quote opens a quoted scalar only where a node can start.
  static bool is_quote_start(const std::string& s, std::size_t j) {
    std::size_t k = j;
    while (k > 0 && (s[k - 1] == ' ' || s[k - 1] == '\t')) --k;
    if (k == 0) return true;
    const char p = s[k - 1];
    return p == ':' || p == '-' || p == ',' || p == '[' || p == '{' || p == '?';
  }

  static bool is_seq_entry(const std::string& t) {
    return t[0] == '-' && (t.size() == 1 || t[1] == ' ');
  }

  // The column (in `t`) of the ':' that ends a block mapping key, or npos.
  static std::size_t map_colon(const std::string& t) {
    if (t[0] == '[' || t[0] == '{' || is_seq_entry(t)) return std::string::npos;
    std::size_t j = 0;
    if (t[0] == '"' || t[0] == '\'') {
      j = quoted_end(t, 0);
      if (j == std::string::npos) return std::string::npos;
      while (j < t.size() && t[j] == ' ') ++j;
      if (j < t.size() && t[j] == ':' && (j + 1 == t.size() || t[j + 1] == ' ')) return j;
      return std::string::npos;
    }
    for (; j < t.size(); ++j) {
      if (t[j] == ':' && (j + 1 == t.size() || t[j + 1] == ' ')) return j;
    }
    return std::string::npos;
  }

  // Index just past the closing quote of the quoted scalar opening at `j`, or npos.
  static std::size_t quoted_end(const std::string& t, std::size_t j) {
    const char q = t[j];
    for (std::size_t k = j + 1; k < t.size(); ++k) {
      if (q == '"' && t[k] == '\\') {
        ++k;
      } else if (t[k] == q) {
        if (q == '\'' && k + 1 < t.size() && t[k + 1] == '\'') {
          ++k;
        } else {
          return k + 1;
        }
      }
    }
    return std::string::npos;
  }

  // The node whose first line is lines_[idx], at indentation `indent`.
  Node block(std::size_t& idx, int indent) {
    const Line& l = lines_[idx];
    if (is_seq_entry(l.text)) return sequence(idx, indent);
    if (map_colon(l.text) != std::string::npos) return mapping(idx, indent);
    return inline_value(idx, l.indent, l.text, l.no, indent);
  }

  Node sequence(std::size_t& idx, int indent) {
    const Line& first = lines_[idx];
    Node seq = Node::make(NodeType::Sequence, "", "?", mark(first.no, first.indent));
    while (idx < lines_.size() && lines_[idx].indent == indent && is_seq_entry(lines_[idx].text)) {
      const Line l = lines_[idx];
      std::size_t off = 1;
      while (off < l.text.size() && l.text[off] == ' ') ++off;
      if (off >= l.text.size()) {
        ++idx;
        if (idx < lines_.size() && lines_[idx].indent > indent) {
          seq.push_back(block(idx, lines_[idx].indent));
        } else {
          seq.push_back(null_at(l.no, l.indent + 1));
        }
      } else {
        // "- item": the item is a node at the column after the dash (compact forms too).
        lines_[idx].indent = l.indent + static_cast<int>(off);
        lines_[idx].text = l.text.substr(off);
        seq.push_back(block(idx, lines_[idx].indent));
      }
      check_no_deeper(idx, indent);
    }
    return seq;
  }

  Node mapping(std::size_t& idx, int indent) {
    const Line& first = lines_[idx];
    Node map = Node::make(NodeType::Map, "", "?", mark(first.no, first.indent));
    while (idx < lines_.size() && lines_[idx].indent == indent) {
      const Line l = lines_[idx];
      const auto colon = map_colon(l.text);
      if (colon == std::string::npos) {
        if (is_seq_entry(l.text)) {
          parse_error(l.no, l.indent, pos(l.no, l.indent), "end of map not found");
        }
        parse_error(l.no, l.indent, pos(l.no, l.indent),
                    "illegal map value: expected 'key: value'");
      }
      std::string ktext = l.text.substr(0, colon);
      while (!ktext.empty() && ktext.back() == ' ') ktext.pop_back();
      const Node key = scalar_node(ktext, l.no, l.indent);
      std::size_t voff = colon + 1;
      while (voff < l.text.size() && l.text[voff] == ' ') ++voff;
      ++idx;
      if (voff < l.text.size()) {
        const std::string vtext = l.text.substr(voff);
        if (is_seq_entry(vtext) || map_colon(vtext) != std::string::npos) {
          if (vtext[0] != '[' && vtext[0] != '{' && vtext[0] != '"' && vtext[0] != '\'') {
            parse_error(l.no, l.indent + static_cast<int>(voff),
                        pos(l.no, l.indent + static_cast<int>(voff)),
                        "illegal map value: a block collection cannot start on its key's line");
          }
        }
        --idx;
        map.append_pair(key,
                        inline_value(idx, l.indent + static_cast<int>(voff), vtext, l.no, indent));
      } else if (idx < lines_.size() && lines_[idx].indent > indent) {
        map.append_pair(key, block(idx, lines_[idx].indent));
      } else if (idx < lines_.size() && lines_[idx].indent == indent &&
                 is_seq_entry(lines_[idx].text)) {
        map.append_pair(key, sequence(idx, indent));  // a sequence at its key's indentation
      } else {
        map.append_pair(key, null_at(l.no, l.indent + static_cast<int>(colon) + 1));
      }
      check_no_deeper(idx, indent);
    }
    return map;
  }

  void check_no_deeper(std::size_t idx, int indent) const {
    if (idx < lines_.size() && lines_[idx].indent > indent) {
      const Line& l = lines_[idx];
      parse_error(l.no, l.indent, pos(l.no, l.indent), "bad indentation");
    }
  }

  YAML::Mark mark(int line, int col) const {
    YAML::Mark m;
    m.line = line;
    m.column = col;
    m.pos = pos(line, col);
    return m;
  }

  Node null_at(int line, int col) const {
    return Node::make(NodeType::Null, "", "?", mark(line, col));
  }

  // A value on one line (a scalar, or a flow collection that may continue on later lines).
  // lines_[idx] holds it; idx is advanced past every line it used.
  Node inline_value(std::size_t& idx, int col, const std::string& text, int line, int indent) {
    if (text[0] == '[' || text[0] == '{') {
      // Gather lines until the brackets balance; positions of every character are kept.
      std::string buf;
      std::vector<std::pair<int, int>> where;
      auto add = [&](const std::string& t, int ln, int c0) {
        for (std::size_t k = 0; k < t.size(); ++k) {
          buf += t[k];
          where.emplace_back(ln, c0 + static_cast<int>(k));
        }
        buf += ' ';
        where.emplace_back(ln, c0 + static_cast<int>(t.size()));
      };
      add(text, line, col);
      ++idx;
      while (!Flow{buf, where, 0, this}.balanced()) {
        if (idx >= lines_.size() || lines_[idx].indent <= indent) {
          parse_error(line, col, pos(line, col), "end of flow collection not found");
        }
        add(lines_[idx].text, lines_[idx].no, lines_[idx].indent);
        ++idx;
      }
      Flow f{buf, where, 0, this};
      Node n = f.node();
      f.skip_ws();
      if (!f.at_end()) f.fail("unexpected text after the flow collection");
      return n;
    }
    ++idx;
    if (idx < lines_.size() && lines_[idx].indent > indent && lines_[idx].no > line) {
      const Line& l = lines_[idx];
      parse_error(l.no, l.indent, pos(l.no, l.indent),
                  "multi-line plain scalars are not supported (quote the value on one line)");
    }
    return scalar_node(text, line, col);
  }

  // A block-context scalar (a key or a value) occupying all of `t`.
  Node scalar_node(const std::string& t, int line, int col) const {
    const char c = t[0];
    if (c == '"' || c == '\'') {
      const auto end = quoted_end(t, 0);
      if (end == std::string::npos) {
        parse_error(line, col, pos(line, col), "end of quoted scalar not found");
      }
      if (end != t.size()) {
        parse_error(line, col + static_cast<int>(end), pos(line, col + static_cast<int>(end)),
                    "unexpected text after a quoted scalar");
      }
      return Node::make(NodeType::Scalar, unquote(t, line, col), "!", mark(line, col));
    }
    return plain(t, line, col);
  }

  Node plain(const std::string& t, int line, int col) const {
    const char c = t[0];
    if (c == '&' || c == '*') {
      parse_error(line, col, pos(line, col), "anchors and aliases are not supported");
    }
    if (c == '|' || c == '>') {
      parse_error(line, col, pos(line, col), "block scalars (| and >) are not supported");
    }
    if (c == '@' || c == '`') {
      parse_error(line, col, pos(line, col),
                  "a plain scalar cannot start with a reserved character");
    }
    if (c == '!') {
      if (t.rfind("!!str ", 0) == 0) {
        const auto off = t.find_first_not_of(' ', 6);
        if (off == std::string::npos) {
          return Node::make(NodeType::Scalar, "", "tag:yaml.org,2002:str", mark(line, col));
        }
        Node inner = scalar_node(t.substr(off), line, col + static_cast<int>(off));
        return Node::make(NodeType::Scalar, inner.Scalar(), "tag:yaml.org,2002:str",
                          mark(line, col));
      }
      parse_error(line, col, pos(line, col), "tags other than !!str are not supported");
    }
    if (t == "~" || t == "null" || t == "Null" || t == "NULL") {
      return Node::make(NodeType::Null, "", "?", mark(line, col));
    }
    return Node::make(NodeType::Scalar, t, "?", mark(line, col));
  }

  static void append_utf8(std::string& out, unsigned long cp) {
    if (cp < 0x80) {
      out += static_cast<char>(cp);
    } else if (cp < 0x800) {
      out += static_cast<char>(0xC0 | (cp >> 6));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else if (cp < 0x10000) {
      out += static_cast<char>(0xE0 | (cp >> 12));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else {
      out += static_cast<char>(0xF0 | (cp >> 18));
      out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    }
  }

  // The content of a complete quoted scalar t (quotes included).
  std::string unquote(const std::string& t, int line, int col) const {
    std::string out;
    const char q = t[0];
    for (std::size_t k = 1; k + 1 < t.size(); ++k) {
      const char c = t[k];
      if (q == '\'') {
        out += c;
        if (c == '\'') ++k;  // '' is one quote
        continue;
      }
      if (c != '\\') {
        out += c;
        continue;
      }
      const char e = t[++k];
      switch (e) {
        case '0':
          out += '\0';
          break;
        case 'a':
          out += '\a';
          break;
        case 'b':
          out += '\b';
          break;
        case 't':
        case '\t':
          out += '\t';
          break;
        case 'n':
          out += '\n';
          break;
        case 'v':
          out += '\v';
          break;
        case 'f':
          out += '\f';
          break;
        case 'r':
          out += '\r';
          break;
        case 'e':
          out += '\x1b';
          break;
        case ' ':
          out += ' ';
          break;
        case '"':
          out += '"';
          break;
        case '/':
          out += '/';
          break;
        case '\\':
          out += '\\';
          break;
        case 'x':
        case 'u':
        case 'U': {
          const std::size_t n = e == 'x' ? 2 : e == 'u' ? 4 : 8;
          if (k + n >= t.size()) {
            parse_error(line, col + static_cast<int>(k), pos(line, col + static_cast<int>(k)),
                        "bad escape sequence");
          }
          const std::string hex = t.substr(k + 1, n);
          if (hex.find_first_not_of("0123456789abcdefABCDEF") != std::string::npos) {
            parse_error(line, col + static_cast<int>(k), pos(line, col + static_cast<int>(k)),
                        "bad escape sequence");
          }
          append_utf8(out, std::stoul(hex, nullptr, 16));
          k += n;
          break;
        }
        default:
          parse_error(line, col + static_cast<int>(k), pos(line, col + static_cast<int>(k)),
                      std::string("unknown escape character: ") + e);
      }
    }
    return out;
  }

  // Flow collections over a buffer with the (line, column) of each character.
  struct Flow {
    const std::string& s;
    const std::vector<std::pair<int, int>>& where;
    std::size_t i;
    const Parser* p;

    [[nodiscard]] bool at_end() const { return i >= s.size(); }
    void skip_ws() {
      while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
    }
    [[noreturn]] void fail(const std::string& msg) const {
      const auto [ln, c] = where[std::min(i, where.size() - 1)];
      parse_error(ln, c, p->pos(ln, c), msg);
    }
    [[nodiscard]] YAML::Mark here() const {
      const auto [ln, c] = where[std::min(i, where.size() - 1)];
      return p->mark(ln, c);
    }
    // Whether every bracket opened is closed (quotes respected).
    [[nodiscard]] bool balanced() const {
      int depth = 0;
      char q = 0;
      for (std::size_t k = 0; k < s.size(); ++k) {
        const char c = s[k];
        if (q != 0) {
          if (q == '"' && c == '\\') {
            ++k;
          } else if (c == q) {
            q = 0;
          }
          continue;
        }
        if (c == '"' || c == '\'') q = c;
        if (c == '[' || c == '{') ++depth;
        if (c == ']' || c == '}') --depth;
      }
      return depth <= 0;
    }

    Node node() {
      skip_ws();
      if (at_end()) fail("a flow node was expected");
      const char c = s[i];
      if (c == '[') return seq();
      if (c == '{') return map();
      if (c == '"' || c == '\'') {
        const std::size_t start = i;
        const auto end = quoted_end(s, i);
        if (end == std::string::npos) fail("end of quoted scalar not found");
        const auto [ln, col] = where[start];
        i = end;
        return Node::make(NodeType::Scalar, p->unquote(s.substr(start, end - start), ln, col), "!",
                          p->mark(ln, col));
      }
      const std::size_t start = i;
      while (i < s.size()) {
        const char d = s[i];
        if (d == ',' || d == ']' || d == '}' || d == '[' || d == '{') break;
        if (d == ':' && (i + 1 >= s.size() || s[i + 1] == ' ' || s[i + 1] == ',' ||
                         s[i + 1] == ']' || s[i + 1] == '}')) {
          break;
        }
        ++i;
      }
      std::string t = s.substr(start, i - start);
      while (!t.empty() && (t.back() == ' ' || t.back() == '\t')) t.pop_back();
      const auto [ln, col] = where[start];
      if (t.empty()) return p->null_at(ln, col);
      return p->plain(t, ln, col);
    }

    Node seq() {
      Node n = Node::make(NodeType::Sequence, "", "?", here());
      ++i;  // '['
      skip_ws();
      if (i < s.size() && s[i] == ']') {
        ++i;
        return n;
      }
      for (;;) {
        n.push_back(node());
        skip_ws();
        if (at_end()) fail("end of flow sequence not found");
        if (s[i] == ':') fail("single-pair mappings in a flow sequence are not supported");
        if (s[i] == ']') {
          ++i;
          return n;
        }
        if (s[i] != ',') fail("expected ',' or ']' in a flow sequence");
        ++i;
        skip_ws();
        if (i < s.size() && s[i] == ']') {
          ++i;
          return n;
        }
      }
    }

    Node map() {
      Node n = Node::make(NodeType::Map, "", "?", here());
      ++i;  // '{'
      skip_ws();
      if (i < s.size() && s[i] == '}') {
        ++i;
        return n;
      }
      for (;;) {
        const Node key = node();
        skip_ws();
        Node value;
        if (i < s.size() && s[i] == ':') {
          ++i;
          skip_ws();
          if (i < s.size() && (s[i] == ',' || s[i] == '}')) {
            value = p->null_at(where[i].first, where[i].second);
          } else {
            value = node();
          }
        } else {
          value = p->null_at(where[std::min(i, where.size() - 1)].first,
                             where[std::min(i, where.size() - 1)].second);
        }
        n.append_pair(key, value);
        skip_ws();
        if (at_end()) fail("end of flow map not found");
        if (s[i] == '}') {
          ++i;
          return n;
        }
        if (s[i] != ',') fail("expected ',' or '}' in a flow map");
        ++i;
        skip_ws();
        if (i < s.size() && s[i] == '}') {
          ++i;
          return n;
        }
      }
    }
  };

  std::vector<Line> raw_;
  std::vector<Line> lines_;
  std::vector<int> starts_;
};

}  // namespace

Node Load(const std::string& input) {
  return Parser(input).document();
}

Node Load(const char* input) {
  return Load(std::string(input));
}

Node Load(std::istream& input) {
  return Load(std::string(std::istreambuf_iterator<char>(input), std::istreambuf_iterator<char>()));
}

Node LoadFile(const std::string& filename) {
  std::ifstream in(filename, std::ios::binary);
  if (!in) throw Exception(Mark::null_mark(), "bad file: " + filename);
  return Load(in);
}

}  // namespace YAML
