// Open Dynamics Engine MiRo-e: a 3.3 kg chassis box, two motor-driven cylinder wheels on hinges,
// a frictionless rear caster ball fixed to the chassis, a ground plane and a ring of static boxes
// forming the circular arena wall; a dRay from the nose is the sonar. Geometry, masses, the
// physics step and the measurements behind them are in docs/body.md.
//
// Robot frame used throughout: origin at the axle centre on the ground, x forward, y left, z up.
//
// Threading: every ODE object is owned by one OdeBody (own world, own self-threaded step
// threading implementation, joint group, geoms; no spaces). ODE is initialised once per process
// (function-local static) and dAllocateODEDataForThread is called lazily in every thread that
// touches an OdeBody. The step is dWorldStep (Dantzig LCP), which uses no global state;
// dWorldQuickStep is not used because its SOR solver reorders constraints with ODE's process-global
// dRandInt(), which would make results depend on what other threads do.
#include <ode/ode.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "body/arena.hpp"
#include "body/body.hpp"
#include "body/registry.hpp"
#include "common/stop.hpp"
#include "common/errors.hpp"

namespace revreplay::body {
namespace {

// ---- geometry and masses (robot frame) ------------------------------------------------------
constexpr double kChassisLength = 0.40;  // m
constexpr double kChassisWidth = 0.16;   // m
constexpr double kChassisHeight = 0.10;  // m
constexpr double kChassisX = -0.05;      // m, box centre = chassis centre of mass (front at +0.15)
constexpr double kChassisZ = 0.08;       // m, box from 0.03 to 0.13 above the ground
constexpr double kWheelWidth = 0.02;     // m
constexpr double kWheelMass = 0.10;      // kg each, on top of the chassis mass
constexpr double kCasterRadius = 0.02;   // m
constexpr double kCasterX = -0.20;       // m, caster ball centre (5 cm from the rear)
constexpr double kSonarZ = kChassisZ;    // m, height of the sonar ray
// Substeps between two polls of BodyConfig::stop (a power of two; ~1 ms of wall time).
constexpr long kStopPollSubsteps = 256;
constexpr double kNoseRadius = 0.01;       // m, wall-collision ball whose tip is the sonar point

// ---- contact and actuation --------------------------------------------------------------------
constexpr double kGravity = 9.81;
constexpr double kMuWheel = 1.0;     // wheel/ground Coulomb friction along the rolling direction
// Sideways the tyres skid at half their load: a robot whose drive pushes it into the wall more
// than ~50 degrees off the wall's normal slides along the wall (closer to the normal its nose
// reaches the wall and the sonar fires). With mu = 1 both ways it could not: the wall's normal
// force passes through the axle (no lever to turn it), both stalled motors push forward at full
// force (no differential left for the heading controller), the nose stays 3-6 cm from the wall
// along the heading (no sonar), and between ~50 and ~66 degrees the robot stayed pinned
// (docs/body.md).
constexpr double kMuWheelLateral = 0.5;
constexpr double kMuCaster = 0.0;    // caster/ground: frictionless ball
constexpr double kMuChassis = 0.5;   // chassis/ground (only if it tips)
constexpr double kMuWall = 0.2;      // footprint or nose/wall
constexpr double kMotorFMax = 0.25;  // N m per wheel (rim force 5.6 N, about half of traction)
constexpr double kMotorCFM = 1e-10;
// Contacts and joints are springs-dampers, turned into ERP/CFM for the substep length h so that
// a shortened substep (event location) does not produce a large correcting velocity.
constexpr double kContactKp = 1e6, kContactKd = 2e3;  // N/m, N s/m: ~13 um static sinkage
constexpr double kJointKp = 1e7, kJointKd = 1e4;

// ---- arena wall -------------------------------------------------------------------------------
constexpr double kWallThickness = 0.05;  // m
constexpr double kWallHeight = 0.30;     // m
constexpr double kWallMaxExcess = 1e-4;  // m, polygon vertex radius - R (inscribed-circle error)
constexpr int kMinWallSegments = 256;

constexpr double kResetClearance = 1e-4;  // m, inadmissible reset poses land this far inside
constexpr int kMaxContacts = 8;
constexpr double kStateTag = 2.0;
constexpr std::size_t kBodyStateSize = 13;
constexpr std::size_t kStateSize = 6 + 3 * kBodyStateSize;

struct Erp {
  double erp, cfm;
};
Erp spring_damper(double h, double kp, double kd) {
  const double den = h * kp + kd;
  return {h * kp / den, 1.0 / den};
}

// Process-wide ODE initialisation plus per-thread data, done on first use in each thread.
void ensure_ode_thread() {
  static const bool initialised = [] { return dInitODE2(0) != 0; }();
  thread_local bool thread_ready = false;
  if (thread_ready) return;
  if (!initialised) throw std::runtime_error("ODE: dInitODE2 failed");
  if (dAllocateODEDataForThread(dAllocateMaskAll) == 0)
    throw std::runtime_error("ODE: dAllocateODEDataForThread failed");
  thread_ready = true;
}


class OdeBody final : public Body {
 public:
  explicit OdeBody(const BodyConfig& cfg) : cfg_(cfg) {
    validate(cfg);
    ensure_ode_thread();
    r_ = 0.5 * cfg.wheel_diameter;
    half_track_ = 0.5 * cfg.wheel_track;

    // A world without its own threading implementation uses ODE's process-wide default one,
    // which is not safe to use from several threads at once: give each world its own.
    threading_ = dThreadingAllocateSelfThreadedImplementation();
    if (threading_ == nullptr) throw std::runtime_error("ODE: no threading implementation");
    world_ = dWorldCreate();
    dWorldSetStepThreadingImplementation(world_, dThreadingImplementationGetFunctions(threading_),
                                         threading_);
    dWorldSetGravity(world_, 0, 0, -kGravity);
    dWorldSetAutoDisableFlag(world_, 0);
    contacts_ = dJointGroupCreate(0);

    ground_ = dCreatePlane(nullptr, 0, 0, 1, 0);
    build_wall();

    dMass m;
    chassis_ = dBodyCreate(world_);
    dMassSetBoxTotal(&m, cfg.mass, kChassisLength, kChassisWidth, kChassisHeight);
    dBodySetMass(chassis_, &m);
    chassis_geom_ = dCreateBox(nullptr, kChassisLength, kChassisWidth, kChassisHeight);
    dGeomSetBody(chassis_geom_, chassis_);
    // Against the wall the robot is the kinematic body's footprint: a vertical disc around the
    // axle and a small ball at the nose (see docs/body.md for why not the box).
    footprint_geom_ = dCreateCylinder(nullptr, kFootprintRadius, kChassisHeight);
    dGeomSetBody(footprint_geom_, chassis_);
    dGeomSetOffsetPosition(footprint_geom_, -kChassisX, 0, 0);
    if (cfg.sonar_offset > kFootprintRadius) {
      nose_geom_ = dCreateSphere(nullptr, kNoseRadius);
      dGeomSetBody(nose_geom_, chassis_);
      dGeomSetOffsetPosition(nose_geom_, cfg.sonar_offset - kNoseRadius - kChassisX, 0, 0);
    }
    // body.wall_contact = box: the chassis box meets the wall instead of the disc; from the axle
    // it spans x in [-0.25, 0.15] m, |y| <= 0.08 m, so its rear corners reach 0.2625 m.
    wall_geom_ = cfg.box_contact ? chassis_geom_ : footprint_geom_;
    footprint_r_ = cfg.box_contact ? std::hypot(0.5 * kChassisLength - kChassisX, 0.5 * kChassisWidth) : kFootprintRadius;
    reach_ = std::max(footprint_r_, cfg.sonar_offset) + 0.02;
    caster_geom_ = dCreateSphere(nullptr, kCasterRadius);
    dGeomSetBody(caster_geom_, chassis_);
    dGeomSetOffsetPosition(caster_geom_, kCasterX - kChassisX, 0, kCasterRadius - kChassisZ);

    for (int i = 0; i < 2; ++i) {
      wheel_[i] = dBodyCreate(world_);
      dMassSetCylinderTotal(&m, kWheelMass, 3, r_, kWheelWidth);
      dBodySetMass(wheel_[i], &m);
      wheel_geom_[i] = dCreateCylinder(nullptr, r_, kWheelWidth);
      dGeomSetBody(wheel_geom_[i], wheel_[i]);
    }
    place(Pose{});
    for (int i = 0; i < 2; ++i) {
      const double side = i == 0 ? 1.0 : -1.0;  // 0 = left (+y), 1 = right
      hinge_[i] = dJointCreateHinge(world_, nullptr);
      dJointAttach(hinge_[i], wheel_[i], chassis_);
      dJointSetHingeAnchor(hinge_[i], 0, side * half_track_, r_);
      dJointSetHingeAxis(hinge_[i], 0, 1, 0);
      dJointSetHingeParam(hinge_[i], dParamFMax, kMotorFMax);
      dJointSetHingeParam(hinge_[i], dParamCFM, kMotorCFM);
      dJointSetHingeParam(hinge_[i], dParamVel, 0);
    }
    ray_ = dCreateRay(nullptr, cfg.sonar_max);
    reset(Pose{});
  }

  ~OdeBody() override {
    ensure_ode_thread();
    dJointGroupDestroy(contacts_);
    dGeomDestroy(ray_);
    for (dGeomID g : wall_) dGeomDestroy(g);
    dGeomDestroy(ground_);
    dGeomDestroy(chassis_geom_);
    dGeomDestroy(caster_geom_);
    dGeomDestroy(footprint_geom_);
    if (nose_geom_ != nullptr) dGeomDestroy(nose_geom_);
    for (dGeomID g : wheel_geom_) dGeomDestroy(g);
    dWorldDestroy(world_);  // destroys bodies and hinges
    dThreadingFreeImplementation(threading_);
  }

  OdeBody(const OdeBody&) = delete;
  OdeBody& operator=(const OdeBody&) = delete;

  void reset(const Pose& p) override {
    ensure_ode_thread();
    dJointGroupEmpty(contacts_);
    place(p);
    command(0, 0);
    contact_ = false;
    sonar_ = compute_sonar();
  }

  void command(double v, double omega) override {
    const double m = cfg_.max_wheel_speed;
    wheel_speed_[0] = std::clamp(v - omega * half_track_, -m, m);
    wheel_speed_[1] = std::clamp(v + omega * half_track_, -m, m);
    apply_motors();
  }

  void step(double dt) override {
    if (!(dt > 0)) return;
    poll_stop(cfg_.stop);
    ensure_ode_thread();
    contact_ = false;
    const double pdt = cfg_.physics_dt;
    // Full substeps, then one shortened substep; a remainder below 1e-6 of a substep is merged
    // into the last full one instead of being taken as a vanishing step.
    const double ratio = dt / pdt;
    long n_full = static_cast<long>(std::floor(ratio));
    double rest = dt - static_cast<double>(n_full) * pdt;
    if (rest < 1e-6 * pdt && n_full > 0) {
      --n_full;
      rest += pdt;
    }
    for (long i = 0; i < n_full; ++i) {
      if ((i & (kStopPollSubsteps - 1)) == kStopPollSubsteps - 1) poll_stop(cfg_.stop);
      substep(pdt);
    }
    if (rest > 0) substep(rest);
    for (std::size_t i = 0; i < 3; ++i) renormalise(i);
    time_ += dt;
    sonar_ = compute_sonar();
  }

  double time() const override { return time_; }

  Pose pose() const override {
    dVector3 a;
    dBodyGetRelPointPos(chassis_, -kChassisX, 0, r_ - kChassisZ, a);
    const dReal* R = dBodyGetRotation(chassis_);
    return Pose{a[0], a[1], wrap_2pi(std::atan2(R[4], R[0]))};
  }

  Twist twist() const override {
    dVector3 v;
    dBodyGetRelPointVel(chassis_, -kChassisX, 0, r_ - kChassisZ, v);
    return Twist{v[0], v[1], dBodyGetAngularVel(chassis_)[2]};
  }

  double sonar() const override { return sonar_; }
  bool wall_contact() const override { return contact_; }

  std::vector<double> save() const override {
    std::vector<double> s;
    s.reserve(kStateSize);
    s.insert(s.end(), {kStateTag, time_, wheel_speed_[0], wheel_speed_[1], contact_ ? 1.0 : 0.0,
                       static_cast<double>(kStateSize)});
    for (std::size_t i = 0; i < 3; ++i) {
      const dBodyID b = body(i);
      const dReal* p = dBodyGetPosition(b);
      const std::array<double, 4>& q = q_pre_[i];
      const dReal* v = dBodyGetLinearVel(b);
      const dReal* w = dBodyGetAngularVel(b);
      s.insert(s.end(),
               {p[0], p[1], p[2], q[0], q[1], q[2], q[3], v[0], v[1], v[2], w[0], w[1], w[2]});
    }
    return s;
  }

  void restore(const std::vector<double>& s) override {
    if (s.size() != kStateSize || s[0] != kStateTag)
      throw std::invalid_argument("ODE body: restore() given a state it did not save");
    ensure_ode_thread();
    time_ = s[1];
    wheel_speed_[0] = s[2];
    wheel_speed_[1] = s[3];
    contact_ = s[4] != 0.0;
    std::size_t k = 6;
    for (std::size_t i = 0; i < 3; ++i) {
      const dBodyID b = body(i);
      const double* x = s.data() + k;
      dBodySetPosition(b, x[0], x[1], x[2]);
      set_quaternion(i, {x[3], x[4], x[5], x[6]});
      dBodySetLinearVel(b, x[7], x[8], x[9]);
      dBodySetAngularVel(b, x[10], x[11], x[12]);
      dBodySetForce(b, 0, 0, 0);
      dBodySetTorque(b, 0, 0, 0);
      k += kBodyStateSize;
    }
    dJointGroupEmpty(contacts_);
    apply_motors();
    sonar_ = compute_sonar();
  }

  std::string name() const override { return "ode"; }

 private:
  static void validate(const BodyConfig& c) {
    auto finite = [](double x) { return std::isfinite(x); };
    if (!finite(c.arena_radius) || c.arena_radius <= 0.3)
      throw InputError("ODE body: arena.radius must be finite and > 0.3 m");
    if (!finite(c.mass) || c.mass <= 0) throw InputError("ODE body: body.mass must be > 0");
    if (!finite(c.wheel_track) || c.wheel_track <= kWheelWidth || c.wheel_track > 0.5)
      throw InputError("ODE body: body.wheel_track must be in (0.02, 0.5] m");
    if (!finite(c.wheel_diameter) || c.wheel_diameter <= 0.02 ||
        0.5 * c.wheel_diameter >= kChassisZ)
      throw InputError("ODE body: body.wheel_diameter must be in (0.02, 0.16) m");
    if (!finite(c.max_wheel_speed) || c.max_wheel_speed <= 0)
      throw InputError("ODE body: body.max_wheel_speed must be > 0");
    if (!finite(c.sonar_offset) || c.sonar_offset < 0 || c.sonar_offset >= c.arena_radius)
      throw InputError("ODE body: body.sonar_offset must be in [0, arena.radius)");
    if (!finite(c.sonar_max) || c.sonar_max <= 0)
      throw InputError("ODE body: body.sonar_max must be > 0");
    if (!finite(c.physics_dt) || c.physics_dt <= 0 || c.physics_dt > 0.05)
      throw InputError("ODE body: body.physics_dt must be in (0, 0.05] s");
  }

  // Regular N-gon of static boxes whose inner faces are tangent to the circle of radius R; N is
  // chosen so that the vertices lie less than kWallMaxExcess outside the circle.
  void build_wall() {
    const double R = cfg_.arena_radius;
    const int n_min =
        static_cast<int>(std::ceil(std::numbers::pi * std::sqrt(R / (2 * kWallMaxExcess))));
    n_wall_ = std::max(kMinWallSegments, n_min);
    dphi_ = 2 * std::numbers::pi / n_wall_;
    const double length = 2 * R * std::tan(0.5 * dphi_) + 1e-4;  // overlap a hair at vertices
    wall_.reserve(static_cast<std::size_t>(n_wall_));
    wall_aabb_.reserve(static_cast<std::size_t>(n_wall_));
    for (int k = 0; k < n_wall_; ++k) {
      const double phi = k * dphi_;
      dGeomID g = dCreateBox(nullptr, kWallThickness, length, kWallHeight);
      const double rc = R + 0.5 * kWallThickness;
      dGeomSetPosition(g, rc * std::cos(phi), rc * std::sin(phi), 0.5 * kWallHeight);
      dMatrix3 rot;
      dRFromAxisAndAngle(rot, 0, 0, 1, phi);
      dGeomSetRotation(g, rot);
      std::array<dReal, 6> aabb;
      dGeomGetAABB(g, aabb.data());
      wall_.push_back(g);
      wall_aabb_.push_back(aabb);
    }
  }

  // Put the robot at rest at p with the wheels and the caster exactly touching the ground.
  void place(const Pose& pose) {
    // A pose that violates the footprint is moved towards the centre until it fits.
    // (The nose ball's centre must stay its radius inside; a point nose when there is no ball.)
    const double R = cfg_.arena_radius;
    const double rn = nose_geom_ != nullptr ? kNoseRadius : 0.0;
    const double k =
        admissible_scale(pose.x, pose.y, pose.theta, R - footprint_r_ - kResetClearance,
                         cfg_.sonar_offset - rn, R - rn - kResetClearance);
    const Pose p{k * pose.x, k * pose.y, pose.theta};
    const double c = std::cos(p.theta), s = std::sin(p.theta);
    auto world_pt = [&](double x, double y, double z) {
      return std::array<double, 3>{p.x + c * x - s * y, p.y + s * x + c * y, z};
    };
    const dQuaternion yaw = {std::cos(0.5 * p.theta), 0, 0, std::sin(0.5 * p.theta)};
    // -pi/2 about x takes the cylinder axis (local z) to the robot's +y.
    const double quarter = 0.25 * std::numbers::pi;
    const dQuaternion tilt = {std::cos(quarter), -std::sin(quarter), 0, 0};
    dQuaternion wq;
    dQMultiply0(wq, yaw, tilt);

    auto put = [&](std::size_t i, const std::array<double, 3>& x, const dQuaternion q) {
      const dBodyID b = body(i);
      dBodySetPosition(b, x[0], x[1], x[2]);
      set_quaternion(i, {q[0], q[1], q[2], q[3]});
      dBodySetLinearVel(b, 0, 0, 0);
      dBodySetAngularVel(b, 0, 0, 0);
      dBodySetForce(b, 0, 0, 0);
      dBodySetTorque(b, 0, 0, 0);
    };
    put(0, world_pt(kChassisX, 0, kChassisZ), yaw);
    put(1, world_pt(0, half_track_, r_), wq);
    put(2, world_pt(0, -half_track_, r_), wq);
  }

  dBodyID body(std::size_t i) const { return i == 0 ? chassis_ : wheel_[i - 1]; }

  // dBodySetQuaternion renormalises, and renormalising is not idempotent in floating point, so
  // writing back the quaternion a step produced does not reproduce it bit for bit. Instead the
  // body's quaternion is always the image of a remembered pre-image q_pre_ under ODE's own
  // setter; save() stores the pre-image, and restore() passes it through the same setter.
  void set_quaternion(std::size_t i, const std::array<double, 4>& q) {
    q_pre_[i] = q;
    const dQuaternion dq = {q[0], q[1], q[2], q[3]};
    dBodySetQuaternion(body(i), dq);
  }
  void renormalise(std::size_t i) {
    const dReal* q = dBodyGetQuaternion(body(i));
    set_quaternion(i, {q[0], q[1], q[2], q[3]});
  }

  void apply_motors() {
    for (int i = 0; i < 2; ++i) dJointSetHingeParam(hinge_[i], dParamVel, wheel_speed_[i] / r_);
  }

  void set_softness(double h) {
    if (h == soft_h_) return;
    soft_h_ = h;
    const Erp j = spring_damper(h, kJointKp, kJointKd);
    dWorldSetERP(world_, j.erp);
    dWorldSetCFM(world_, j.cfm);
    contact_soft_ = spring_damper(h, kContactKp, kContactKd);
  }

  // Collide g (on body b) with static geometry `other`; returns the number of contacts made.
  // With `merge` (wheel on ground), the two contacts ODE reports for a cylinder lying on a plane
  // (the lowest points of its two rims, 2 cm apart) are replaced by their mean: the lowest point
  // of the wheel's mid-plane circle, with the depth there. Two rigid friction points scrub when
  // the robot turns, and the Coulomb problem then has no unique solution (the turn rate came out
  // 11 % low); depth-weighting them lets a micro-camber move the contact sideways (4 % low). A
  // single mid-plane contact models a narrow, crowned tyre. A tilted wheel touching with one rim
  // only keeps that contact.
  // With fdir (wheel on ground), mu acts along fdir and mu2 across it.
  int collide(dGeomID g, dBodyID b, dGeomID other, double mu, const double* fdir,
              bool merge = false, double mu2 = 0) {
    std::array<dContactGeom, kMaxContacts> cg;
    int n = dCollide(g, other, kMaxContacts, cg.data(), sizeof(dContactGeom));
    if (merge && n == 2) {
      for (int a = 0; a < 3; ++a) {
        cg[0].pos[a] = 0.5 * (cg[0].pos[a] + cg[1].pos[a]);
        cg[0].normal[a] = 0.5 * (cg[0].normal[a] + cg[1].normal[a]);
      }
      const double len =
          std::sqrt(cg[0].normal[0] * cg[0].normal[0] + cg[0].normal[1] * cg[0].normal[1] +
                    cg[0].normal[2] * cg[0].normal[2]);
      for (int a = 0; a < 3; ++a) cg[0].normal[a] /= len;
      cg[0].depth = 0.5 * (cg[0].depth + cg[1].depth);
      n = 1;
    }
    for (int i = 0; i < n; ++i) {
      dContact c{};
      c.geom = cg[static_cast<std::size_t>(i)];
      c.surface.mode = dContactSoftERP | dContactSoftCFM;
      if (mu > 0) c.surface.mode |= dContactApprox1;
      c.surface.mu = mu;
      c.surface.soft_erp = contact_soft_.erp;
      c.surface.soft_cfm = contact_soft_.cfm;
      if (fdir != nullptr) {  // ODE expects fdir1 perpendicular to the normal
        const dReal* nrm = c.geom.normal;
        const double dn = fdir[0] * nrm[0] + fdir[1] * nrm[1] + fdir[2] * nrm[2];
        double t[3] = {fdir[0] - dn * nrm[0], fdir[1] - dn * nrm[1], fdir[2] - dn * nrm[2]};
        const double len = std::sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
        if (len > 1e-9) {
          c.surface.mode |= dContactFDir1 | dContactMu2;
          for (int a = 0; a < 3; ++a) c.fdir1[a] = t[a] / len;
          c.surface.mu2 = mu2;
        }
      }
      dJointID j = dJointCreateContact(world_, contacts_, &c);
      dJointAttach(j, b, nullptr);
    }
    return n;
  }

  void collide_with_wall(dGeomID g, dBodyID b, int k0, int half) {
    dReal box[6];
    dGeomGetAABB(g, box);
    for (int d = -half; d <= half; ++d) {
      const int k = ((k0 + d) % n_wall_ + n_wall_) % n_wall_;
      const auto& w = wall_aabb_[static_cast<std::size_t>(k)];
      if (box[0] > w[1] || box[1] < w[0] || box[2] > w[3] || box[3] < w[2] || box[4] > w[5] ||
          box[5] < w[4])
        continue;
      if (collide(g, b, wall_[static_cast<std::size_t>(k)], kMuWall, nullptr) > 0) contact_ = true;
    }
  }

  void substep(double h) {
    set_softness(h);
    const dReal* R = dBodyGetRotation(chassis_);
    const double fwd[3] = {R[0], R[4], R[8]};  // chassis x axis: rolling direction of the wheels
    collide(wheel_geom_[0], wheel_[0], ground_, kMuWheel, fwd, true, kMuWheelLateral);
    collide(wheel_geom_[1], wheel_[1], ground_, kMuWheel, fwd, true, kMuWheelLateral);
    collide(caster_geom_, chassis_, ground_, kMuCaster, nullptr);
    collide(chassis_geom_, chassis_, ground_, kMuChassis, nullptr);

    dVector3 a;  // axle centre
    dBodyGetRelPointPos(chassis_, -kChassisX, 0, r_ - kChassisZ, a);
    const double rho = std::hypot(a[0], a[1]);
    if (rho + reach_ >= cfg_.arena_radius) {
      const double phi = std::atan2(a[1], a[0]);
      const int k0 = static_cast<int>(std::lround(wrap_2pi(phi) / dphi_)) % n_wall_;
      // Wall segments within reach_ of the axle lie within this angle of its direction.
      const double span = std::asin(std::min(1.0, reach_ / cfg_.arena_radius)) * 1.5 + 0.05;
      const int half = std::min(n_wall_ / 2, static_cast<int>(std::ceil(span / dphi_)) + 1);
      collide_with_wall(wall_geom_, chassis_, k0, half);
      if (nose_geom_ != nullptr) collide_with_wall(nose_geom_, chassis_, k0, half);
    }
    if (dWorldStep(world_, h) == 0) throw std::runtime_error("ODE: dWorldStep failed");
    dJointGroupEmpty(contacts_);
  }

  // Ray from the nose along the (ground-projected) heading against the wall boxes.
  double compute_sonar() const {
    const Pose p = pose();
    const double R = cfg_.arena_radius;
    const double ux = std::cos(p.theta), uy = std::sin(p.theta);
    const double nx = p.x + cfg_.sonar_offset * ux, ny = p.y + cfg_.sonar_offset * uy;
    const double n2 = nx * nx + ny * ny;
    if (n2 >= R * R) return 0.0;
    // Broad phase: the polygon lies outside the inscribed circle, so the ray cannot hit it
    // before it leaves the circle; find the circle exit and try the segments around it.
    const double nu = nx * ux + ny * uy;
    const double s_circle = -nu + std::sqrt(nu * nu - n2 + R * R);
    if (s_circle >= cfg_.sonar_max) return cfg_.sonar_max;
    dGeomRaySet(ray_, nx, ny, kSonarZ, ux, uy, 0);
    dGeomRaySetLength(ray_, cfg_.sonar_max);
    const double hx = nx + s_circle * ux, hy = ny + s_circle * uy;
    const int k0 = static_cast<int>(std::lround(wrap_2pi(std::atan2(hy, hx)) / dphi_)) % n_wall_;
    double best = cfg_.sonar_max;
    bool hit = false;
    auto try_segment = [&](int k) {
      dContactGeom cg;
      k = (k % n_wall_ + n_wall_) % n_wall_;
      if (dCollide(ray_, wall_[static_cast<std::size_t>(k)], 1, &cg, sizeof(dContactGeom)) > 0) {
        hit = true;
        best = std::min(best, static_cast<double>(cg.depth));
      }
    };
    for (int d = -2; d <= 2; ++d) try_segment(k0 + d);
    if (!hit)
      for (int k = 0; k < n_wall_; ++k) try_segment(k);  // grazing ray: exhaustive fallback
    return std::clamp(best, 0.0, cfg_.sonar_max);
  }

  BodyConfig cfg_;
  double r_ = 0, half_track_ = 0;
  dWorldID world_ = nullptr;
  dThreadingImplementationID threading_ = nullptr;
  dJointGroupID contacts_ = nullptr;
  dGeomID ground_ = nullptr;
  std::vector<dGeomID> wall_;
  std::vector<std::array<dReal, 6>> wall_aabb_;
  int n_wall_ = 0;
  double dphi_ = 0;
  dBodyID chassis_ = nullptr;
  std::array<dBodyID, 2> wheel_{};
  dGeomID chassis_geom_ = nullptr, caster_geom_ = nullptr;
  dGeomID footprint_geom_ = nullptr, nose_geom_ = nullptr;
  double reach_ = 0;  // m, bound on |wall-collision geometry - axle|
  dGeomID wall_geom_ = nullptr;  // footprint_geom_, or chassis_geom_ with box_contact
  double footprint_r_ = kFootprintRadius;  // m, radius around the axle that must stay inside
  std::array<dGeomID, 2> wheel_geom_{};
  std::array<dJointID, 2> hinge_{};
  dGeomID ray_ = nullptr;

  std::array<std::array<double, 4>, 3> q_pre_{};  // see set_quaternion()
  std::array<double, 2> wheel_speed_{};           // m/s rim speed targets (left, right), saturated
  double time_ = 0;
  bool contact_ = false;
  double sonar_ = 0;
  double soft_h_ = -1;
  Erp contact_soft_{0.2, 1e-5};
};

}  // namespace

namespace {

class Miro final : public Kind {
 public:
  std::string summary() const override { return "the MiRo-e as a rigid body in the Open Dynamics Engine (default)"; }
  std::unique_ptr<Body> make(const BodyConfig& cfg) const override { return std::make_unique<OdeBody>(cfg); }
  // Wheel-driven: the saturated wheels bound it (contacts only slow it).
  SpeedBounds bounds(const BodyConfig& cfg) const override { return differential_drive_bounds(cfg); }
  bool box_contact() const override { return true; }
};

}  // namespace

const Kind& ode_body() {
  static const Miro k;
  return k;
}

}  // namespace revreplay::body
