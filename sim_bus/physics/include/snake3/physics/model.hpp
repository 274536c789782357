#pragma once
// The FUM Snake-3 as a MuJoCo model, generated from the robot parameters (the same numbers the
// gait and its Lagrange dynamics use), never a hand-written model file that can drift from them.
//
// MuJoCo 2.2.2 (Debian) has no mjSpec model-building API, so generate_mjcf() writes MJCF text and
// World::create() loads it through an in-memory VFS file with mj_loadXML. The text is also what
// `snake3-physics mjcf` prints, for inspection in MuJoCo's own viewer.
//
// Geometry (docs/physics.md, "Model"): the worm moves in the vertical x-z plane; link 1 (head)
// is the root, its front end at x = 0, the body extends toward -x, so head-first is +x. Each link
// frame sits on its front joint axis; joint i (between link i and link i+1) is a hinge about +y,
// its angle being the paper's relative angle φ_i = θ_{i+1} - θ_i (eq. 41) with the paper's sign.
// The root has the planar freedoms x, z and pitch θ_1. Link bodies collide with the floor only.
#include <string>
#include <vector>

namespace snake3::sim::physics {

enum class LinkEnd {
  kFlat,     // rectangular Plexiglas sidewalls: sharp bottom corners under the joint axes
  kRounded,  // paper section 6.1: the ends are arcs about the joint axes (radius = axis height)
};

// The body (config keys robot.*). Lists have one entry per link, head first.
struct BodyParams {
  std::vector<double> link_length_m;  // joint to joint
  std::vector<double> link_mass_kg;
  std::vector<double> com_offset_m;  // from the link's head-side joint (the paper's d_i)
  std::vector<double> inertia_kgm2;  // about the CoM, pitch axis
  double width_m = 0.075;
  double height_m = 0.060;
  double joint_axis_height_m = 0.030;  // above the link's bottom
  LinkEnd link_end = LinkEnd::kRounded;

  [[nodiscard]] int links() const { return static_cast<int>(link_length_m.size()); }
  [[nodiscard]] double total_mass_kg() const;
  [[nodiscard]] double body_length_m() const;
};

// n equal links, uniform (CoM at mid-link, I = m l^2 / 12): the FUM Snake-3 defaults.
[[nodiscard]] BodyParams uniform_body(int links, double link_length_m, double link_mass_kg);

// A block of floor (the terrain, docs/terrain.md): x from x0 to x1 (m, head first = +x, the head's
// front at x = 0 at the start), its top at top_z (m).
struct FloorBox {
  double x0_m = 0, x1_m = 0, top_z_m = 0;
};

// The world around it and how it is integrated.
struct WorldParams {
  // Empty: the flat floor, a plane at z = 0. Otherwise the floor is these boxes over a plane at
  // trench_bottom_z_m, the bottom of every gap between them (named "floor" either way).
  std::vector<FloorBox> floor_boxes;
  double trench_bottom_z_m = 0;
  double mu = 0.3;             // Coulomb friction, link on floor (contact.mu)
  double gravity_mps2 = 9.81;  // contact.gravity
  double joint_range_rad = 125.0 * 3.14159265358979323846 / 360.0;  // ± half of limits.joint_range
  // Fixed step (s). 0.5 ms: the servo's P law is stiff on the light tail link (K/I ~ 3e4
  // s^-2), the hard stops are made as stiff as 4 steps allow, and MuJoCo wants the contact time
  // constant >= 2 steps. docs/physics.md has the convergence check (0.25 / 0.5 / 1 ms).
  double timestep_s = 0.0005;
  // Contact stiffness as a time constant (solref[0]): 10 ms sinks the resting robot ~1 mm into
  // the floor; stiffer (5 ms) makes the servo-contact loop buzz on rolling ends, softer (20 ms,
  // MuJoCo's default) blurs the impacts the link-end comparison is about.
  double contact_timeconst_s = 0.01;
  double contact_dampratio = 1.0;  // solref[1]
  // Reflected rotor inertia at each joint (kg m^2). The AX-12's 254:1 gearbox makes the motor's
  // rotor felt at the output; small against the links (m l^2/12 ≈ 7e-5), kept small so the
  // measured torques stay comparable with the Lagrange model (which has none).
  double armature_kgm2 = 1.0e-5;
  double gear_damping_nmsprad = 0.001;  // gearbox viscous loss with torque off (N·m·s/rad)
};

// MJCF text of the body on a floor. Deterministic: the same parameters give the same bytes.
[[nodiscard]] std::string generate_mjcf(const BodyParams& body, const WorldParams& world);

// Empty when the parameters describe a body the model can build; otherwise what is wrong.
[[nodiscard]] std::string validate(const BodyParams& body, const WorldParams& world);

}  // namespace snake3::sim::physics
