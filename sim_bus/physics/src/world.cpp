#include "snake3/physics/world.hpp"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstring>

namespace snake3::sim::physics {
namespace {

constexpr const char* kModelFile = "snake3.xml";

struct VfsDeleter {
  void operator()(mjVFS* v) const {
    mj_deleteVFS(v);
    delete v;
  }
};

}  // namespace

Result<std::unique_ptr<World>, PhysicsError> World::create(const BodyParams& body,
                                                           const WorldParams& world,
                                                           const MotorParams& motor) {
  if (auto why = validate(body, world); !why.empty()) return fail(PhysicsError{why});
  if (!(motor.stall_torque_nm > 0.0) || !(motor.no_load_speed_radps > 0.0)) {
    return fail(PhysicsError{"motor stall torque and no-load speed must be > 0"});
  }
  std::unique_ptr<World> w(new World());
  w->mjcf_ = generate_mjcf(body, world);
  w->motor_ = motor;
  w->world_ = world;

  // mjVFS holds 2000 file names of 1000 bytes: far too big for the stack.
  std::unique_ptr<mjVFS, VfsDeleter> vfs(new mjVFS);
  mj_defaultVFS(vfs.get());
  const int size = static_cast<int>(w->mjcf_.size());
  if (mj_makeEmptyFileVFS(vfs.get(), kModelFile, size) != 0) {
    return fail(PhysicsError{"MuJoCo VFS: cannot make the in-memory model file"});
  }
  std::memcpy(vfs->filedata[vfs->nfile - 1], w->mjcf_.data(), w->mjcf_.size());
  char error[1024] = {};
  w->model_ = mj_loadXML(kModelFile, vfs.get(), error, static_cast<int>(sizeof error));
  if (w->model_ == nullptr) {
    return fail(PhysicsError{std::string("MuJoCo rejected the generated model: ") + error});
  }
  w->data_ = mj_makeData(w->model_);
  if (w->data_ == nullptr) return fail(PhysicsError{"MuJoCo: out of memory for mjData"});

  w->joints_ = body.links() - 1;
  const auto nj = static_cast<std::size_t>(w->joints_);
  w->qpos_adr_.resize(nj);
  w->dof_adr_.resize(nj);
  for (int j = 0; j < w->joints_; ++j) {
    const std::string name = "joint" + std::to_string(j + 1);
    const int id = mj_name2id(w->model_, mjOBJ_JOINT, name.c_str());
    if (id < 0) return fail(PhysicsError{"generated model lacks " + name});
    const auto k = static_cast<std::size_t>(j);
    w->qpos_adr_[k] = w->model_->jnt_qposadr[id];
    w->dof_adr_[k] = w->model_->jnt_dofadr[id];
  }
  w->goal_rad_.assign(nj, 0.0);
  w->torque_nm_.assign(nj, 0.0);
  w->duty_.assign(nj, 0.0);
  w->demand_nm_.assign(nj, 0.0);
  w->peak_nm_.assign(nj, 0.0);
  w->servo_.assign(nj, ServoSettings{});
  w->terrain_ = !world.floor_boxes.empty();
  w->bottom_geom_ = mj_name2id(w->model_, mjOBJ_GEOM, "floor");
  w->link_length_m_ = body.link_length_m;
  mj_forward(w->model_, w->data_);
  return w;
}

World::~World() {
  if (data_ != nullptr) mj_deleteData(data_);
  if (model_ != nullptr) mj_deleteModel(model_);
}

double World::time_s() const {
  return data_->time;
}
double World::timestep_s() const {
  return model_->opt.timestep;
}

void World::set_goal(int joint, double goal_rad) {
  goal_rad_[static_cast<std::size_t>(joint)] = goal_rad;
}

void World::set_servo(int joint, const ServoSettings& settings) {
  servo_[static_cast<std::size_t>(joint)] = settings;
}

const ServoSettings& World::servo(int joint) const {
  return servo_[static_cast<std::size_t>(joint)];
}

void World::hold_current() {
  for (int j = 0; j < joints_; ++j) {
    const auto k = static_cast<std::size_t>(j);
    goal_rad_[k] = data_->qpos[qpos_adr_[k]];
  }
}

void World::apply_servo_law() {
  const double back_emf = motor_.back_emf_damping();
  for (std::size_t k = 0; k < goal_rad_.size(); ++k) {
    const ServoSettings& s = servo_[k];
    const double angle = data_->qpos[qpos_adr_[k]];
    const double duty = drive_fraction(s, goal_rad_[k] - angle);
    // The drive goes in as the actuator's control; the back-EMF as joint damping, which MuJoCo's
    // Euler integrator treats implicitly (the term is too stiff for an explicit step on the
    // lightest links). A disabled servo free-wheels: only the gearbox's own loss.
    data_->ctrl[k] = motor_.stall_torque_nm * duty;
    model_->dof_damping[dof_adr_[k]] =
        world_.gear_damping_nmsprad + (s.torque_enabled ? back_emf : 0.0);
    duty_[k] = duty;
    demand_nm_[k] = motor_.stall_torque_nm * demand_fraction(s, goal_rad_[k] - angle);
  }
}

void World::step() {
  apply_servo_law();
  mj_step(model_, data_);
  kinematics_stale_ = true;
  for (std::size_t k = 0; k < goal_rad_.size(); ++k) {
    // Motor torque over this step: drive minus back-EMF at the step's end velocity (the value the
    // implicit integration used).
    const double omega = data_->qvel[dof_adr_[k]];
    const double t = motor_torque(motor_, servo_[k], duty_[k], omega);
    torque_nm_[k] = t;
    if (servo_[k].torque_enabled) demand_nm_[k] -= motor_.back_emf_damping() * omega;
    peak_nm_[k] = std::max(peak_nm_[k], std::fabs(torque_nm_[k]));
    work_j_ += std::fabs(t * omega) * model_->opt.timestep;
  }
}

int World::step_to(double t_s) {
  const double dt = model_->opt.timestep;
  int steps = 0;
  while (data_->time + 0.5 * dt < t_s) {
    step();
    ++steps;
  }
  return steps;
}

JointState World::joint(int joint) const {
  const auto k = static_cast<std::size_t>(joint);
  return JointState{data_->qpos[qpos_adr_[k]], data_->qvel[dof_adr_[k]], torque_nm_[k], duty_[k],
                    demand_nm_[k]};
}

double World::take_peak_torque(int joint) {
  const auto k = static_cast<std::size_t>(joint);
  const double p = peak_nm_[k];
  peak_nm_[k] = 0.0;
  return p;
}

void World::refresh_kinematics() {
  if (kinematics_stale_) {
    // mj_step leaves the derived quantities of the state *before* the integration; bring
    // positions and the subtree CoM up to the current qpos.
    mj_kinematics(model_, data_);
    mj_comPos(model_, data_);
    kinematics_stale_ = false;
  }
}

Vec3 World::axis_point(int p) {
  refresh_kinematics();
  const int link = std::min(p, joints_);  // body ids: 1 = link1 (world = 0)
  const int id = link + 1;
  double x = data_->xpos[3 * id], z = data_->xpos[3 * id + 2];
  if (p > joints_) {
    // The tail's rear axis: -l along the tail link's own x axis (xmat is row-major 3x3).
    const double l = link_length_m_[static_cast<std::size_t>(joints_)];
    x -= l * data_->xmat[9 * id + 0];
    z -= l * data_->xmat[9 * id + 6];
  }
  return Vec3{x, data_->xpos[3 * id + 1], z};
}

bool World::touches_bottom() const {
  if (!terrain_) return false;
  for (int i = 0; i < data_->ncon; ++i) {
    if (data_->contact[i].geom1 == bottom_geom_ || data_->contact[i].geom2 == bottom_geom_) {
      return true;
    }
  }
  return false;
}

Vec3 World::com() {
  refresh_kinematics();
  const int root = 1;  // link1: its subtree is the whole robot
  return Vec3{data_->subtree_com[3 * root], data_->subtree_com[3 * root + 1],
              data_->subtree_com[3 * root + 2]};
}

double World::head_pitch_rad() const {
  const int id = mj_name2id(model_, mjOBJ_JOINT, "root_pitch");
  return data_->qpos[model_->jnt_qposadr[id]];
}

int World::contacts() const {
  return data_->ncon;
}

}  // namespace snake3::sim::physics
