// Kinematic unicycle body: the commanded (v, omega) is mapped to wheel rim speeds, each wheel
// saturates independently at max_wheel_speed, and the resulting constant twist is integrated
// exactly over each step (straight segment or circular arc). The footprint is a disc of radius
// kFootprintRadius around the axle centre plus the nose point at sonar_offset; a step that would
// carry the footprint through the wall is projected back onto the wall (the wall is frictionless:
// the body slides along it) and reported as wall contact. See docs/body.md.
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "body/arena.hpp"
#include "body/body.hpp"
#include "body/registry.hpp"
#include "common/errors.hpp"

namespace revreplay::body {
namespace {

constexpr double kInset = 1e-12;           // m, projected positions land this far inside
constexpr double kContactTol = 1e-9;       // m, footprint this close to the wall = touching
constexpr double kResetClearance = 1e-4;   // m, inadmissible reset poses land this far inside
constexpr double kStateTag = 1.0;          // first entry of save(), identifies the body type
constexpr std::size_t kStateSize = 11;

// sin(a)/a, accurate for small a.
double sinc(double a) {
  const double a2 = a * a;
  if (a2 < 1e-8) return 1.0 - a2 / 6.0 * (1.0 - a2 / 20.0);
  return std::sin(a) / a;
}


struct Vec2 {
  double x = 0, y = 0;
};

double norm(Vec2 a) { return std::hypot(a.x, a.y); }

class KinematicBody final : public Body {
 public:
  explicit KinematicBody(const BodyConfig& cfg) : cfg_(cfg) {
    if (!(cfg.arena_radius > kFootprintRadius + 0.01) || !std::isfinite(cfg.arena_radius))
      throw InputError("kinematic body: arena.radius must exceed the footprint radius 0.12 m by 0.01 m");
    if (!(cfg.wheel_track > 0) || !(cfg.max_wheel_speed > 0))
      throw InputError("kinematic body: body.wheel_track and body.max_wheel_speed must be > 0");
    if (!(cfg.sonar_offset >= 0) || cfg.sonar_offset >= cfg.arena_radius)
      throw InputError("kinematic body: body.sonar_offset must be in [0, arena.radius)");
    if (!(cfg.sonar_max > 0)) throw InputError("kinematic body: body.sonar_max must be > 0");
    reset(Pose{});
  }

  void reset(const Pose& p) override {
    pose_ = Pose{p.x, p.y, wrap_2pi(p.theta)};
    v_ = omega_ = 0;
    twist_ = Twist{};
    contact_ = false;
    // A reset pose that violates the footprint is moved towards the centre until it fits.
    const double R = cfg_.arena_radius;
    const double s =
        admissible_scale(pose_.x, pose_.y, pose_.theta, R - kFootprintRadius - kResetClearance,
                         cfg_.sonar_offset, R - kResetClearance);
    pose_.x *= s;
    pose_.y *= s;
  }

  void command(double v, double omega) override {
    const double half = 0.5 * cfg_.wheel_track;
    const double m = cfg_.max_wheel_speed;
    const double vl = std::clamp(v - omega * half, -m, m);
    const double vr = std::clamp(v + omega * half, -m, m);
    v_ = 0.5 * (vl + vr);
    omega_ = (vr - vl) / cfg_.wheel_track;
  }

  void step(double dt) override {
    if (!(dt > 0)) return;
    const double a = omega_ * dt;
    const double chord = v_ * dt * sinc(0.5 * a);
    const double mid = pose_.theta + 0.5 * a;
    Vec2 q{pose_.x + chord * std::cos(mid), pose_.y + chord * std::sin(mid)};
    const Vec2 old{pose_.x, pose_.y};
    pose_.theta = wrap_2pi(pose_.theta + a);
    const bool projected = project(q);
    pose_.x = q.x;
    pose_.y = q.y;
    contact_ = projected || touching();
    if (projected) {
      twist_ = Twist{(q.x - old.x) / dt, (q.y - old.y) / dt, omega_};
    } else {
      twist_ = Twist{v_ * std::cos(pose_.theta), v_ * std::sin(pose_.theta), omega_};
    }
    time_ += dt;
  }

  double time() const override { return time_; }
  Pose pose() const override { return pose_; }
  Twist twist() const override { return twist_; }
  double sonar() const override {
    return sonar_range(pose_, cfg_.arena_radius, cfg_.sonar_offset, cfg_.sonar_max);
  }
  bool wall_contact() const override { return contact_; }

  std::vector<double> save() const override {
    return {kStateTag, time_,     pose_.x,   pose_.y,      pose_.theta,         v_,
            omega_,    twist_.vx, twist_.vy, twist_.omega, contact_ ? 1.0 : 0.0};
  }

  void restore(const std::vector<double>& s) override {
    if (s.size() != kStateSize || s[0] != kStateTag)
      throw std::invalid_argument("kinematic body: restore() given a state it did not save");
    time_ = s[1];
    pose_ = Pose{s[2], s[3], s[4]};
    v_ = s[5];
    omega_ = s[6];
    twist_ = Twist{s[7], s[8], s[9]};
    contact_ = s[10] != 0.0;
  }

  std::string name() const override { return "kinematic"; }

 private:
  // Admissible axle positions q for the current heading u: |q| <= R - r (disc) and
  // |q + o u| <= R (nose), the intersection of two discs. Projects q onto it (nearest point);
  // returns whether q had to move.
  bool project(Vec2& q) const {
    const double a = cfg_.arena_radius - kFootprintRadius;
    const double big_r = cfg_.arena_radius;
    const Vec2 c{-cfg_.sonar_offset * std::cos(pose_.theta),
                 -cfg_.sonar_offset * std::sin(pose_.theta)};  // centre of the nose disc
    auto in1 = [&](Vec2 p) { return norm(p) <= a; };
    auto in2 = [&](Vec2 p) { return norm(Vec2{p.x - c.x, p.y - c.y}) <= big_r; };
    if (in1(q) && in2(q)) return false;
    auto p1 = [&](Vec2 p) {
      const double n = norm(p);
      if (n <= a) return p;
      const double s = (a - kInset) / n;
      return Vec2{p.x * s, p.y * s};
    };
    auto p2 = [&](Vec2 p) {
      const Vec2 d{p.x - c.x, p.y - c.y};
      const double n = norm(d);
      if (n <= big_r) return p;
      const double s = (big_r - kInset) / n;
      return Vec2{c.x + d.x * s, c.y + d.y * s};
    };
    const Vec2 q1 = p1(q);
    if (in2(q1)) {
      q = q1;
      return true;
    }
    const Vec2 q2 = p2(q);
    if (in1(q2)) {
      q = q2;
      return true;
    }
    // Both constraints active: nearest intersection point of the two boundary circles, pulled
    // a hair inside both.
    const double d = norm(c);
    if (d == 0) {  // zero offset: the nose disc contains the axle disc
      q = q1;
      return true;
    }
    const Vec2 e{c.x / d, c.y / d};
    const double along = (a * a - big_r * big_r + d * d) / (2 * d);
    const double h = std::sqrt(std::max(0.0, a * a - along * along));
    const Vec2 i1{along * e.x - h * e.y, along * e.y + h * e.x};
    const Vec2 i2{along * e.x + h * e.y, along * e.y - h * e.x};
    auto dist2 = [&](Vec2 p) { return (p.x - q.x) * (p.x - q.x) + (p.y - q.y) * (p.y - q.y); };
    Vec2 best = dist2(i1) <= dist2(i2) ? i1 : i2;
    // Pull towards the origin, which is strictly inside both discs.
    const double n = norm(best);
    if (n > 0) {
      const double s = (n - 1e-9) / n;
      best = Vec2{best.x * s, best.y * s};
    }
    q = best;
    return true;
  }

  bool touching() const {
    const double ux = std::cos(pose_.theta), uy = std::sin(pose_.theta);
    const double r_axle = std::hypot(pose_.x, pose_.y);
    const double r_nose =
        std::hypot(pose_.x + cfg_.sonar_offset * ux, pose_.y + cfg_.sonar_offset * uy);
    return r_axle >= cfg_.arena_radius - kFootprintRadius - kContactTol ||
           r_nose >= cfg_.arena_radius - kContactTol;
  }

  BodyConfig cfg_;
  Pose pose_;
  Twist twist_;
  double v_ = 0, omega_ = 0;  // effective (saturated) command
  double time_ = 0;
  bool contact_ = false;
};

}  // namespace

namespace {

class Unicycle final : public Kind {
 public:
  std::string summary() const override { return "a kinematic unicycle (fast sweeps)"; }
  std::unique_ptr<Body> make(const BodyConfig& cfg) const override { return std::make_unique<KinematicBody>(cfg); }
  SpeedBounds bounds(const BodyConfig& cfg) const override { return differential_drive_bounds(cfg); }
};

}  // namespace

const Kind& kinematic_body() {
  static const Unicycle k;
  return k;
}

}  // namespace revreplay::body
