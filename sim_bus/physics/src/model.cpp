#include "snake3/physics/model.hpp"

#include <cmath>
#include <cstdio>
#include <numeric>
#include <string_view>

namespace snake3::sim::physics {
namespace {

// Fixed-format numbers: locale-independent and identical run to run.
std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

void append(std::string& out, std::string_view s) {
  out.append(s);
}

}  // namespace

double BodyParams::total_mass_kg() const {
  return std::accumulate(link_mass_kg.begin(), link_mass_kg.end(), 0.0);
}

double BodyParams::body_length_m() const {
  return std::accumulate(link_length_m.begin(), link_length_m.end(), 0.0);
}

BodyParams uniform_body(int links, double link_length_m, double link_mass_kg) {
  BodyParams b;
  const auto n = static_cast<std::size_t>(links < 0 ? 0 : links);
  b.link_length_m.assign(n, link_length_m);
  b.link_mass_kg.assign(n, link_mass_kg);
  b.com_offset_m.assign(n, link_length_m / 2.0);
  b.inertia_kgm2.assign(n, link_mass_kg * link_length_m * link_length_m / 12.0);
  return b;
}

std::string validate(const BodyParams& body, const WorldParams& world) {
  const auto n = body.link_length_m.size();
  if (n < 2) return "the body needs at least 2 links";
  if (body.link_mass_kg.size() != n || body.com_offset_m.size() != n ||
      body.inertia_kgm2.size() != n) {
    return "link_length, link_mass, com_offset and inertia need one entry per link";
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!(body.link_length_m[i] > 0.0)) return "link lengths must be > 0";
    if (!(body.link_mass_kg[i] > 0.0)) return "link masses must be > 0";
    if (!(body.inertia_kgm2[i] > 0.0)) return "link inertias must be > 0";
    if (body.com_offset_m[i] < 0.0 || body.com_offset_m[i] > body.link_length_m[i]) {
      return "a CoM offset must lie on its link (0..length)";
    }
  }
  if (!(body.width_m > 0.0) || !(body.height_m > 0.0)) return "width and height must be > 0";
  if (!(body.joint_axis_height_m > 0.0) || body.joint_axis_height_m >= body.height_m) {
    return "joint_axis_height must lie inside the link (0 < h_axis < height)";
  }
  for (const FloorBox& f : world.floor_boxes) {
    if (!(f.x1_m > f.x0_m) || !(f.top_z_m > world.trench_bottom_z_m)) {
      return "a floor block must have a length and stand above the trench bottom";
    }
  }
  if (!(world.mu >= 0.0)) return "mu must be >= 0";
  if (!(world.gravity_mps2 >= 0.0)) return "gravity must be >= 0";
  if (!(world.timestep_s > 0.0) || world.timestep_s > 0.01) return "timestep must be in (0, 10 ms]";
  if (world.contact_timeconst_s < 2.0 * world.timestep_s) {
    return "contact time constant must be at least two steps (MuJoCo stability rule)";
  }
  if (!(world.joint_range_rad > 0.0) || world.joint_range_rad > 3.1) {
    return "joint range must be in (0, 3.1] rad each way";
  }
  return {};
}

std::string generate_mjcf(const BodyParams& body, const WorldParams& world) {
  const int n = body.links();
  const double ha = body.joint_axis_height_m;  // axis above the link's bottom
  const double top = body.height_m - ha;       // axis below the link's top
  const double half_w = body.width_m / 2.0;
  const std::string solref = num(world.contact_timeconst_s) + " " + num(world.contact_dampratio);
  const std::string friction = num(world.mu) + " 0.005 0.0001";

  std::string x;
  x.reserve(8192);
  append(x, "<mujoco model=\"snake3\">\n");
  // Euler with implicit joint damping: the back-EMF damping (up to 0.24 N·m·s/rad on a 3e-4
  // kg m^2 tail) is integrated implicitly, so it never limits the step.
  append(x, "  <option timestep=\"" + num(world.timestep_s) + "\" gravity=\"0 0 " +
                num(-world.gravity_mps2) +
                "\" integrator=\"Euler\" cone=\"elliptic\" solver=\"Newton\" iterations=\"100\" "
                "tolerance=\"1e-10\"/>\n");
  append(x, "  <compiler angle=\"radian\" inertiafromgeom=\"false\"/>\n");
  append(x, "  <size njmax=\"200\" nconmax=\"100\"/>\n");
  append(x, "  <default>\n");
  // Links collide with the floor only (contype 2 / conaffinity 1 vs the floor's 1 / 2).
  append(x, "    <geom contype=\"2\" conaffinity=\"1\" condim=\"3\" friction=\"" + friction +
                "\" solref=\"" + solref +
                "\" solimp=\"0.95 0.99 0.001\" rgba=\"0.8 0.6 0.2 1\"/>\n");
  // The hard stops: as stiff as the step allows (time constant 4 steps), so 1.5 N·m pushes
  // the light tail link less than a degree past its stop.
  append(x, "    <joint armature=\"" + num(world.armature_kgm2) + "\" damping=\"" +
                num(world.gear_damping_nmsprad) + "\" solreflimit=\"" +
                num(4.0 * world.timestep_s) + " 1\" solimplimit=\"0.95 0.99 0.001\"/>\n");
  append(x, "  </default>\n");
  append(x, "  <worldbody>\n");
  if (world.floor_boxes.empty()) {
    append(x,
           "    <geom name=\"floor\" type=\"plane\" size=\"50 50 0.1\" contype=\"1\" "
           "conaffinity=\"2\" rgba=\"0.5 0.5 0.5 1\"/>\n");
  } else {
    // The terrain: the gaps' bottom as the plane, the floor's blocks standing on it.
    append(x, "    <geom name=\"floor\" type=\"plane\" pos=\"0 0 " + num(world.trench_bottom_z_m) +
                  "\" size=\"50 50 0.1\" contype=\"1\" conaffinity=\"2\" "
                  "rgba=\"0.3 0.3 0.3 1\"/>\n");
    for (std::size_t b = 0; b < world.floor_boxes.size(); ++b) {
      const FloorBox& f = world.floor_boxes[b];
      const double hx = (f.x1_m - f.x0_m) / 2.0;
      const double hz = (f.top_z_m - world.trench_bottom_z_m) / 2.0;
      append(x, "    <geom name=\"ground" + std::to_string(b) + "\" type=\"box\" pos=\"" +
                    num(f.x0_m + hx) + " 0 " + num(world.trench_bottom_z_m + hz) + "\" size=\"" +
                    num(hx) + " 1 " + num(hz) +
                    "\" contype=\"1\" conaffinity=\"2\" rgba=\"0.5 0.5 0.5 1\"/>\n");
    }
  }

  std::string indent = "    ";
  for (int i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const double l = body.link_length_m[k];
    const std::string name = "link" + std::to_string(i + 1);
    if (i == 0) {
      // Straight and resting on the floor: the axis line at its height above the bottom.
      append(x, indent + "<body name=\"" + name + "\" pos=\"0 0 " + num(ha) + "\">\n");
      append(x, indent +
                    "  <joint name=\"root_x\" type=\"slide\" axis=\"1 0 0\" armature=\"0\" "
                    "damping=\"0\"/>\n");
      append(x, indent +
                    "  <joint name=\"root_z\" type=\"slide\" axis=\"0 0 1\" armature=\"0\" "
                    "damping=\"0\"/>\n");
      append(x, indent +
                    "  <joint name=\"root_pitch\" type=\"hinge\" axis=\"0 1 0\" "
                    "armature=\"0\" damping=\"0\"/>\n");
    } else {
      const double prev = body.link_length_m[k - 1];
      append(x, indent + "<body name=\"" + name + "\" pos=\"" + num(-prev) + " 0 0\">\n");
      append(x, indent + "  <joint name=\"joint" + std::to_string(i) +
                    "\" type=\"hinge\" axis=\"0 1 0\" limited=\"true\" range=\"" +
                    num(-world.joint_range_rad) + " " + num(world.joint_range_rad) + "\"/>\n");
    }
    // The CoM on the axis line, d_i behind the front joint, as in the Lagrange model (eq. 15-16).
    const double inertia = body.inertia_kgm2[k];
    append(x, indent + "  <inertial pos=\"" + num(-body.com_offset_m[k]) + " 0 0\" mass=\"" +
                  num(body.link_mass_kg[k]) + "\" diaginertia=\"" + num(inertia) + " " +
                  num(inertia) + " " + num(inertia) + "\"/>\n");
    // Only the pitch inertia matters: the planar root forbids roll and yaw. Equal diagonal
    // entries keep MuJoCo's triangle-inequality check satisfied for any value.
    if (body.link_end == LinkEnd::kFlat) {
      // The rectangular sidewall: a box from joint to joint, its bottom corners under the axes.
      const double cz = (top - ha) / 2.0;  // box centre height relative to the axis line
      append(x, indent + "  <geom name=\"" + name + "_box\" type=\"box\" pos=\"" + num(-l / 2.0) +
                    " 0 " + num(cz) + "\" size=\"" + num(l / 2.0) + " " + num(half_w) + " " +
                    num(body.height_m / 2.0) + "\"/>\n");
    } else {
      // Section 6.1's curvilinear sidewall: below the axis line the profile is the convex hull of
      // two arcs of radius h_axis about the joint axes (a capsule from joint to joint: a link
      // rolls over its ends instead of striking the floor with a corner); above it, the box.
      append(x, indent + "  <geom name=\"" + name + "_keel\" type=\"capsule\" fromto=\"0 0 0 " +
                    num(-l) + " 0 0\" size=\"" + num(ha) + "\"/>\n");
      append(x, indent + "  <geom name=\"" + name + "_box\" type=\"box\" pos=\"" + num(-l / 2.0) +
                    " 0 " + num(top / 2.0) + "\" size=\"" + num(l / 2.0) + " " + num(half_w) + " " +
                    num(top / 2.0) + "\"/>\n");
    }
    indent += "  ";
  }
  for (int i = n - 1; i >= 0; --i) {
    indent.resize(indent.size() - 2);
    append(x, indent + "</body>\n");
  }
  append(x, "  </worldbody>\n");
  append(x, "  <actuator>\n");
  for (int i = 1; i < n; ++i) {
    // Torque sources; the servo law (servo_model.hpp) sets ctrl every step.
    append(x, "    <motor name=\"servo" + std::to_string(i) + "\" joint=\"joint" +
                  std::to_string(i) + "\" gear=\"1\" ctrllimited=\"false\"/>\n");
  }
  append(x, "  </actuator>\n");
  append(x, "</mujoco>\n");
  return x;
}

}  // namespace snake3::sim::physics
