#pragma once
// yaml-cpp-lite: the part of yaml-cpp's API that snake3 uses (config/, sim_bus's chain
// YAML), with yaml-cpp 0.7's semantics, for the static ARMv4T build only: Debian 12 serves no
// yaml-cpp source, and its armel library is ARMv5TE code against glibc. The host builds keep
// Debian's yaml-cpp; tests/ check this one against the same config tests (docs/armv4t.md).
//
// The YAML it reads: block mappings and sequences (indentation, "- " items, compact
// "- key: v" items, a sequence at its key's indentation), flow [..] and {..} (over several
// lines too), plain, 'single' and "double" quoted scalars, comments, "---"/"..." document
// markers (the first document is loaded), the secondary tag "!!str". Anchors, aliases, block
// scalars (| >), multi-line plain scalars and other tags are a ParserException naming the line:
// the project's configs use none of them.
//
// Node semantics follow yaml-cpp: a Node is a handle; copying it shares the node; `a = b`
// makes a's node refer to b's content (every handle of a sees it); reset(b) rebinds a alone;
// a const operator[] never inserts (a missing key is an undefined node), a non-const one
// inserts lazily (the entry appears when assigned); Tag() is "!" for a quoted scalar and "?"
// for a plain one; Mark() is 0-based (line, column) of where the node starts.
#include <cstddef>
#include <iterator>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace YAML {

struct Mark {
  int pos = -1;
  int line = -1;
  int column = -1;
  static Mark null_mark() { return {}; }
  [[nodiscard]] bool is_null() const { return line < 0; }
};

class Exception : public std::runtime_error {
 public:
  Exception(const Mark& mark_, const std::string& msg_)
      : std::runtime_error(build_what(mark_, msg_)), mark(mark_), msg(msg_) {}
  Mark mark;
  std::string msg;

 private:
  static std::string build_what(const Mark& m, const std::string& msg);
};

class ParserException : public Exception {
 public:
  using Exception::Exception;
};
class RepresentationException : public Exception {
 public:
  using Exception::Exception;
};
class InvalidNode : public RepresentationException {
 public:
  explicit InvalidNode(const std::string& key = "")
      : RepresentationException(Mark::null_mark(),
                                key.empty() ? "invalid node; this may result from using a map "
                                              "iterator as a sequence iterator, or vice-versa"
                                            : "invalid node; first invalid key: \"" + key + "\"") {}
};
class BadConversion : public RepresentationException {
 public:
  explicit BadConversion(const Mark& m) : RepresentationException(m, "bad conversion") {}
};
template <class T>
class TypedBadConversion : public BadConversion {
 public:
  explicit TypedBadConversion(const Mark& m) : BadConversion(m) {}
};
class BadSubscript : public RepresentationException {
 public:
  BadSubscript(const Mark& m, const std::string& key)
      : RepresentationException(m, "operator[] call on a scalar (key: \"" + key + "\")") {}
};

struct NodeType {
  enum value { Undefined, Null, Scalar, Sequence, Map };
};

class Node;
namespace detail {
struct Data;
struct Holder;
}  // namespace detail

class iterator_value;
class const_iterator;

class Node {
 public:
  Node();                                    // a null node
  explicit Node(NodeType::value type);       // an empty node of that type
  explicit Node(const std::string& scalar);  // a plain scalar
  Node(const Node&) = default;               // the same node
  Node(Node&&) noexcept = default;
  ~Node();
  Node& operator=(const Node& rhs);  // this node now refers to rhs's content
  Node& operator=(Node&& rhs) { return *this = static_cast<const Node&>(rhs); }

  [[nodiscard]] NodeType::value Type() const;
  [[nodiscard]] bool IsDefined() const { return Type() != NodeType::Undefined; }
  [[nodiscard]] bool IsNull() const { return Type() == NodeType::Null; }
  [[nodiscard]] bool IsScalar() const { return Type() == NodeType::Scalar; }
  [[nodiscard]] bool IsSequence() const { return Type() == NodeType::Sequence; }
  [[nodiscard]] bool IsMap() const { return Type() == NodeType::Map; }
  explicit operator bool() const { return IsDefined(); }

  [[nodiscard]] const std::string& Scalar() const;
  [[nodiscard]] const std::string& Tag() const;
  [[nodiscard]] YAML::Mark Mark() const;
  [[nodiscard]] std::size_t size() const;

  template <class T>
  [[nodiscard]] T as() const;
  template <class T, class S>
  [[nodiscard]] T as(const S& fallback) const;

  // Maps by key; sequences by index (an integral key).
  [[nodiscard]] const Node operator[](const std::string& key) const;
  Node operator[](const std::string& key);
  [[nodiscard]] const Node operator[](const char* key) const { return (*this)[std::string(key)]; }
  Node operator[](const char* key) { return (*this)[std::string(key)]; }
  template <class I, std::enable_if_t<std::is_integral_v<I>, int> = 0>
  [[nodiscard]] const Node operator[](I index) const {
    return at_index(static_cast<long long>(index));
  }
  template <class I, std::enable_if_t<std::is_integral_v<I>, int> = 0>
  Node operator[](I index) {
    return at_index_mut(static_cast<long long>(index));
  }

  void push_back(const Node& item);
  void reset(const Node& rhs = Node());
  [[nodiscard]] bool is(const Node& rhs) const { return holder_ == rhs.holder_; }

  [[nodiscard]] const_iterator begin() const;
  [[nodiscard]] const_iterator end() const;

  // Parser access (yaml.cpp).
  static Node make(NodeType::value type, std::string scalar, std::string tag, YAML::Mark mark);
  void append_pair(const Node& key, const Node& value);

 private:
  friend class const_iterator;
  explicit Node(std::shared_ptr<detail::Holder> h) : holder_(std::move(h)) {}
  [[nodiscard]] Node at_index(long long i) const;
  Node at_index_mut(long long i);
  [[nodiscard]] std::string describe_key_for_invalid() const;
  std::shared_ptr<detail::Holder> holder_;
};

// What iterating yields: the element (a sequence) or the (key, value) pair (a map).
class iterator_value : public Node, public std::pair<Node, Node> {
 public:
  iterator_value()
      : Node(NodeType::Undefined),
        std::pair<Node, Node>(Node(NodeType::Undefined), Node(NodeType::Undefined)) {}
  explicit iterator_value(const Node& element)
      : Node(element),
        std::pair<Node, Node>(Node(NodeType::Undefined), Node(NodeType::Undefined)) {}
  iterator_value(const Node& key, const Node& value)
      : Node(NodeType::Undefined), std::pair<Node, Node>(key, value) {}
};

class const_iterator {
 public:
  using iterator_category = std::forward_iterator_tag;
  using value_type = iterator_value;
  using difference_type = std::ptrdiff_t;
  using pointer = const iterator_value*;
  using reference = const iterator_value&;

  const_iterator() = default;
  reference operator*() const { return cur_; }
  pointer operator->() const { return &cur_; }
  const_iterator& operator++() {
    ++i_;
    settle();
    return *this;
  }
  const_iterator operator++(int) {
    const_iterator old = *this;
    ++*this;
    return old;
  }
  bool operator==(const const_iterator& o) const { return data_ == o.data_ && i_ == o.i_; }
  bool operator!=(const const_iterator& o) const { return !(*this == o); }

 private:
  friend class Node;
  const_iterator(std::shared_ptr<detail::Data> d, std::size_t i) : data_(std::move(d)), i_(i) {
    settle();
  }
  void settle();  // skips entries never assigned; loads cur_
  std::shared_ptr<detail::Data> data_;
  std::size_t i_ = 0;
  iterator_value cur_;
};
using iterator = const_iterator;

// Conversions (yaml-cpp's convert<T>::decode rules for the types snake3 reads).
namespace detail {
bool decode(const Node& n, std::string& out);
bool decode(const Node& n, bool& out);
bool decode(const Node& n, double& out);
bool decode(const Node& n, float& out);
bool decode(const Node& n, long long& out);
bool decode(const Node& n, unsigned long long& out);
template <class T>
bool decode_integral(const Node& n, T& out) {
  if constexpr (std::is_signed_v<T>) {
    long long v = 0;
    if (!decode(n, v)) return false;
    if (v < static_cast<long long>(std::numeric_limits<T>::min()) ||
        v > static_cast<long long>(std::numeric_limits<T>::max())) {
      return false;
    }
    out = static_cast<T>(v);
  } else {
    unsigned long long v = 0;
    if (!decode(n, v)) return false;
    if (v > static_cast<unsigned long long>(std::numeric_limits<T>::max())) return false;
    out = static_cast<T>(v);
  }
  return true;
}
}  // namespace detail

template <class T>
T Node::as() const {
  if (!IsDefined()) throw InvalidNode(describe_key_for_invalid());
  T out{};
  bool ok = false;
  if constexpr (std::is_same_v<T, Node>) {
    return *this;
  } else if constexpr (std::is_same_v<T, bool> || std::is_same_v<T, std::string> ||
                       std::is_same_v<T, double> || std::is_same_v<T, float> ||
                       std::is_same_v<T, long long> || std::is_same_v<T, unsigned long long>) {
    ok = detail::decode(*this, out);
  } else if constexpr (std::is_integral_v<T>) {
    ok = detail::decode_integral(*this, out);
  } else {
    static_assert(sizeof(T) == 0, "yaml-cpp-lite: no conversion for this type");
  }
  if (!ok) throw TypedBadConversion<T>(Mark());
  return out;
}

template <class T, class S>
T Node::as(const S& fallback) const {
  if (!IsDefined()) return fallback;
  try {
    return as<T>();
  } catch (const BadConversion&) {
    return fallback;
  }
}

// The first document of `input` (a null node when there is none).
Node Load(const std::string& input);
Node Load(const char* input);
Node Load(std::istream& input);
Node LoadFile(const std::string& filename);

}  // namespace YAML
