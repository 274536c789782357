// The generated MuJoCo model (model.hpp): built from the robot parameters, checked for what it
// refuses, deterministic text, and a body that MuJoCo loads with the masses and links asked for.
#include <gtest/gtest.h>

#include "snake3/physics/model.hpp"
#include "snake3/physics/world.hpp"

namespace snake3::sim::physics {
namespace {

BodyParams fum_snake3() {
  return uniform_body(9, 0.07444, 0.15556);
}

TEST(Model, FumSnake3DefaultsWeigh1_4KgAndMeasure670Mm) {
  const BodyParams b = fum_snake3();
  EXPECT_EQ(b.links(), 9);
  EXPECT_NEAR(b.total_mass_kg(), 1.4, 1e-3);    // paper section 6
  EXPECT_NEAR(b.body_length_m(), 0.670, 1e-3);  // paper section 6
  EXPECT_NEAR(b.inertia_kgm2[0], 0.15556 * 0.07444 * 0.07444 / 12.0, 1e-12);
  EXPECT_TRUE(validate(b, WorldParams{}).empty());
}

TEST(Model, RefusesImpossibleBodies) {
  BodyParams b = fum_snake3();
  b.link_mass_kg.pop_back();
  EXPECT_FALSE(validate(b, WorldParams{}).empty());
  b = fum_snake3();
  b.joint_axis_height_m = b.height_m;
  EXPECT_FALSE(validate(b, WorldParams{}).empty());
  b = fum_snake3();
  b.com_offset_m[3] = 1.0;
  EXPECT_FALSE(validate(b, WorldParams{}).empty());
  WorldParams w;
  w.contact_timeconst_s = w.timestep_s;  // softer than two steps: MuJoCo goes unstable
  EXPECT_FALSE(validate(fum_snake3(), w).empty());
  auto created = World::create(uniform_body(1, 0.1, 0.1), WorldParams{});
  ASSERT_FALSE(created.has_value());
  EXPECT_NE(created.error().message.find("at least 2 links"), std::string::npos);
}

TEST(Model, TheSameParametersGiveTheSameText) {
  EXPECT_EQ(generate_mjcf(fum_snake3(), WorldParams{}), generate_mjcf(fum_snake3(), WorldParams{}));
}

TEST(Model, LinkEndShapeChangesOnlyTheGeoms) {
  BodyParams flat = fum_snake3();
  flat.link_end = LinkEnd::kFlat;
  const std::string rounded_text = generate_mjcf(fum_snake3(), WorldParams{});
  const std::string flat_text = generate_mjcf(flat, WorldParams{});
  EXPECT_EQ(flat_text.find("capsule"), std::string::npos);
  EXPECT_NE(rounded_text.find("capsule"), std::string::npos);
}

TEST(Model, MujocoLoadsItWithEightServosAndTheBodyAtRestOnTheFloor) {
  auto created = World::create(fum_snake3(), WorldParams{});
  ASSERT_TRUE(created.has_value()) << created.error().message;
  World& w = *created.value();
  EXPECT_EQ(w.joints(), 8);
  EXPECT_DOUBLE_EQ(w.timestep_s(), 0.0005);
  const Vec3 c = w.com();
  EXPECT_NEAR(c.x, -fum_snake3().body_length_m() / 2.0, 1e-9);  // head at x = 0, body toward -x
  EXPECT_NEAR(c.z, 0.030, 1e-9);  // the CoM on the axis line, 30 mm up
  // Straight and held: half a second later it has settled, not moved.
  w.hold_current();
  w.step_to(0.5);
  EXPECT_NEAR(w.com().x, -0.335, 1e-3);
  EXPECT_NEAR(w.com().z, 0.030, 1e-3);
  EXPECT_GT(w.contacts(), 0);
}

}  // namespace
}  // namespace snake3::sim::physics
