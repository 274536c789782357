#pragma once
// Errors as values at the boundaries of the control loop.
//
// A minimal expected-like type: C++20 has no std::expected, and pulling in a library for ~80
// lines is not worth a dependency. Result<T, E> holds either a T or an E; Result<void, E> is a
// status. Both are [[nodiscard]] so an ignored error is a compile warning (an error in CI).
#include <cassert>
#include <cstddef>
#include <type_traits>
#include <utility>
#include <variant>

namespace snake3 {

template <class E>
struct Unexpected {
  E error;
};
template <class E>
Unexpected(E) -> Unexpected<E>;

template <class E>
[[nodiscard]] constexpr Unexpected<E> fail(E e) {
  return Unexpected<E>{std::move(e)};
}

namespace detail {
// A Result of small, trivially copyable parts (a byte count and an error code, a servo's reply
// and a bus error: every Result of the control loop) keeps both parts side by side with a
// flag, not in a std::variant. GCC splits such a struct into registers; a variant it builds in
// memory and reloads with wider loads than the stores that wrote its index byte, and that
// reload stalls (no store-to-load forwarding) on every call that returns one.
template <class T, class E>
struct PlainResult
    : std::bool_constant<(std::is_trivially_copyable_v<T> && std::is_trivially_copyable_v<E> &&
                          std::is_default_constructible_v<T> &&
                          std::is_default_constructible_v<E> && sizeof(T) + sizeof(E) <= 16)> {};
template <class E>
struct PlainResult<void, E> : std::false_type {};
template <class T, class E>
inline constexpr bool kPlainResult = PlainResult<T, E>::value;
}  // namespace detail

template <class T, class E, bool Plain = detail::kPlainResult<T, E>>
class [[nodiscard]] Result {
 public:
  using value_type = T;
  using error_type = E;

  constexpr Result(T value) : v_(std::in_place_index<0>, std::move(value)) {}            // NOLINT
  constexpr Result(Unexpected<E> e) : v_(std::in_place_index<1>, std::move(e.error)) {}  // NOLINT

  [[nodiscard]] constexpr bool has_value() const { return v_.index() == 0; }
  constexpr explicit operator bool() const { return has_value(); }

  // Unchecked in a release build, as std::expected's operator* is: asking a Result for what it
  // does not hold is a bug (the assert catches it in debug and sanitizer builds), and the
  // check std::get would add costs a branch and a throw path on every access in the loop.
  constexpr T& value() & {
    holds(0);
    return std::get<0>(v_);
  }
  constexpr const T& value() const& {
    holds(0);
    return std::get<0>(v_);
  }
  constexpr T&& value() && {
    holds(0);
    return std::get<0>(std::move(v_));
  }
  constexpr const E& error() const {
    holds(1);
    return std::get<1>(v_);
  }
  constexpr T value_or(T fallback) const { return has_value() ? std::get<0>(v_) : fallback; }

  constexpr T* operator->() { return &value(); }
  constexpr const T* operator->() const { return &value(); }
  constexpr T& operator*() & { return value(); }
  constexpr const T& operator*() const& { return value(); }

 private:
  // Tells the compiler which alternative is held, so std::get needs no check.
  constexpr void holds(std::size_t index) const {
    assert(v_.index() == index);
    if (v_.index() != index) __builtin_unreachable();
  }

  std::variant<T, E> v_;
};

template <class T, class E>
class [[nodiscard]] Result<T, E, true> {
 public:
  using value_type = T;
  using error_type = E;

  constexpr Result(T value) : value_(value), ok_(true) {}  // NOLINT
  constexpr Result(Unexpected<E> e) : error_(e.error) {}   // NOLINT

  [[nodiscard]] constexpr bool has_value() const { return ok_; }
  constexpr explicit operator bool() const { return ok_; }

  constexpr T& value() & {
    assert(ok_);
    return value_;
  }
  constexpr const T& value() const& {
    assert(ok_);
    return value_;
  }
  constexpr T&& value() && {
    assert(ok_);
    return std::move(value_);
  }
  constexpr const E& error() const {
    assert(!ok_);
    return error_;
  }
  constexpr T value_or(T fallback) const { return ok_ ? value_ : fallback; }

  constexpr T* operator->() { return &value(); }
  constexpr const T* operator->() const { return &value(); }
  constexpr T& operator*() & { return value(); }
  constexpr const T& operator*() const& { return value(); }

 private:
  T value_{};
  E error_{};
  bool ok_ = false;
};

template <class E>
class [[nodiscard]] Result<void, E, false> {
 public:
  using value_type = void;
  using error_type = E;

  constexpr Result() = default;
  constexpr Result(Unexpected<E> e) : ok_(false), e_(std::move(e.error)) {}  // NOLINT

  [[nodiscard]] constexpr bool has_value() const { return ok_; }
  constexpr explicit operator bool() const { return ok_; }
  constexpr const E& error() const {
    assert(!ok_);
    return e_;
  }

 private:
  bool ok_ = true;
  E e_{};
};

}  // namespace snake3
