// Result<T, E> holds a value or an error. Small trivially copyable parts are kept as plain
// fields (the control loop's results: byte counts, replies, error codes), anything else in a
// std::variant; both forms must behave the same.
#include <gtest/gtest.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <type_traits>
#include <vector>

#include "snake3/core/result.hpp"

namespace {

using snake3::fail;
using snake3::Result;

enum class Err : std::uint8_t { kA, kB };

struct Small {
  std::uint8_t bits = 7;
  bool flag = true;
};

// The plain form is chosen exactly for small trivially copyable parts, and stays trivially
// copyable itself (so it is returned in registers).
static_assert(snake3::detail::kPlainResult<std::size_t, Err>);
static_assert(snake3::detail::kPlainResult<Small, Err>);
static_assert(!snake3::detail::kPlainResult<std::string, Err>);
static_assert(!snake3::detail::kPlainResult<std::size_t, std::string>);
static_assert(std::is_trivially_copyable_v<Result<std::size_t, Err>>);
static_assert(std::is_trivially_copyable_v<Result<Small, Err>>);

template <class R>
class ResultForms : public ::testing::Test {};

// One plain form, one variant form, each with a value whose default differs from the one used.
struct PlainCase {
  using R = Result<std::size_t, Err>;
  static std::size_t value() { return 42; }
  static std::size_t other() { return 9; }
};
struct VariantCase {
  using R = Result<std::vector<int>, Err>;
  static std::vector<int> value() { return {1, 2, 3}; }
  static std::vector<int> other() { return {9}; }
};
using Cases = ::testing::Types<PlainCase, VariantCase>;
TYPED_TEST_SUITE(ResultForms, Cases);

TYPED_TEST(ResultForms, AValueIsHeldAndReadBack) {
  typename TypeParam::R r = TypeParam::value();
  ASSERT_TRUE(r);
  EXPECT_TRUE(r.has_value());
  EXPECT_EQ(*r, TypeParam::value());
  EXPECT_EQ(r.value(), TypeParam::value());
  EXPECT_EQ(r.value_or(TypeParam::other()), TypeParam::value());
}

TYPED_TEST(ResultForms, AnErrorIsHeldAndReadBack) {
  typename TypeParam::R r = fail(Err::kB);
  ASSERT_FALSE(r);
  EXPECT_FALSE(r.has_value());
  EXPECT_EQ(r.error(), Err::kB);
  EXPECT_EQ(r.value_or(TypeParam::other()), TypeParam::other());
}

TYPED_TEST(ResultForms, AssignmentReplacesValueByErrorAndBack) {
  typename TypeParam::R r = TypeParam::value();
  r = fail(Err::kA);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error(), Err::kA);
  r = TypeParam::other();
  ASSERT_TRUE(r);
  EXPECT_EQ(*r, TypeParam::other());
  const auto copy = r;
  ASSERT_TRUE(copy);
  EXPECT_EQ(*copy, TypeParam::other());
}

TYPED_TEST(ResultForms, ModifiedThroughItsAccessors) {
  typename TypeParam::R r = TypeParam::value();
  *r = TypeParam::other();
  EXPECT_EQ(r.value(), TypeParam::other());
  auto moved = std::move(r).value();
  EXPECT_EQ(moved, TypeParam::other());
}

TEST(Result, MembersAreReachedThroughTheArrow) {
  Result<Small, Err> r = Small{3, false};
  ASSERT_TRUE(r);
  EXPECT_EQ(r->bits, 3);
  EXPECT_FALSE(r->flag);
  r->bits = 5;
  EXPECT_EQ((*r).bits, 5);
}

TEST(Result, AStatusIsOkOrAnError) {
  Result<void, Err> ok;
  EXPECT_TRUE(ok);
  Result<void, Err> bad = fail(Err::kB);
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error(), Err::kB);
}

}  // namespace
