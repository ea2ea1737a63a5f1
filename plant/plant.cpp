#include "plant/plant.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace uvms::plant {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

Eigen::Quaterniond to_quat(const Vec4& c) { return Eigen::Quaterniond(c(3), c(0), c(1), c(2)); }

// 0.5 quat x (0, w), coefficients x, y, z, w.
Vec4 quat_rate(const Vec4& q, const model::Vec3& w) {
  const model::Vec3 qv = q.head<3>();
  Vec4 d;
  d.head<3>() = 0.5 * (q(3) * w + qv.cross(w));
  d(3) = -0.5 * qv.dot(w);
  return d;
}

// T_Theta: Euler rates from the body angular velocity (ZYX).
model::Mat3 body_to_euler_rate(double roll, double pitch) {
  const double cf = std::cos(roll), sf = std::sin(roll);
  const double ct = std::cos(pitch), tt = std::tan(pitch);
  model::Mat3 m;
  m << 1, sf * tt, cf * tt, 0, cf, -sf, 0, sf / ct, cf / ct;
  return m;
}

}  // namespace

PlantOptions plant_options(const config::PlantSection& s) {
  PlantOptions o;
  o.dt_ns = std::llround(s.dt_s * 1e9);
  for (int i = 0; i < 12; ++i) o.tau_max(i) = s.tau_max[static_cast<std::size_t>(i)];
  o.safe_joint_damping = s.safe_joint_damping;
  return o;
}

PlantOptions plant_options(const config::Scenario& s) {
  PlantOptions o = plant_options(s.plant);
  o.sensors = s.sensors;
  o.sensor_seed = config::vehicle_seed(s);  // per vehicle of a fleet
  o.actuators = s.actuators;
  return o;
}

NoiseLevels noise_levels(const config::Scenario& s) {
  return noise_levels(s.sensors, static_cast<double>(plant_options(s.plant).dt_ns) * 1e-9);
}

InitialState initial_state(const config::InitialSection& s) {
  InitialState x;
  x.p = model::Vec3(s.position[0], s.position[1], s.position[2]);
  x.quat =
      model::quaternion_from_euler(model::Vec3(s.rpy_deg[0], s.rpy_deg[1], s.rpy_deg[2]) * kDeg);
  for (int i = 0; i < 6; ++i) {
    const auto j = static_cast<std::size_t>(i);
    x.q_m(i) = s.q_m_deg[j] * kDeg;
    x.zeta(i) = s.nu[j];
    x.zeta(6 + i) = s.dq_m_deg_s[j] * kDeg;
  }
  return x;
}

void velocity_q(const Eigen::Quaterniond& quat, const model::Vec3& rpy, const model::Vec12& zeta,
                model::Vec12& dq) {
  dq.head<3>() = quat.toRotationMatrix() * zeta.head<3>();
  dq.segment<3>(3) = body_to_euler_rate(rpy(0), rpy(1)) * zeta.segment<3>(3);
  dq.tail<6>() = zeta.tail<6>();
}

void acceleration_q(const Eigen::Quaterniond& quat, const model::Vec3& rpy,
                    const model::Vec12& zeta, const model::Vec12& dq, const model::Vec12& dzeta,
                    model::Vec12& ddq) {
  const model::Vec3 v = zeta.head<3>(), w = zeta.segment<3>(3);
  // v = R^T deta1  =>  dv = R^T ddeta1 - w x v.
  ddq.head<3>() = quat.toRotationMatrix() * (dzeta.head<3>() + w.cross(v));
  // w = T_Theta^-1 dTheta  =>  dw = T_Theta^-1 ddTheta + d(T_Theta^-1)/dt dTheta.
  const double cf = std::cos(rpy(0)), sf = std::sin(rpy(0));
  const double ct = std::cos(rpy(1)), st = std::sin(rpy(1));
  const double fd = dq(3), td = dq(4), pd = dq(5);
  model::Vec3 tdot;
  tdot(0) = -ct * td * pd;
  tdot(1) = -sf * fd * td + (ct * cf * fd - st * sf * td) * pd;
  tdot(2) = -cf * fd * td + (-ct * sf * fd - st * cf * td) * pd;
  ddq.segment<3>(3) = body_to_euler_rate(rpy(0), rpy(1)) * (dzeta.segment<3>(3) - tdot);
  ddq.tail<6>() = dzeta.tail<6>();
}

Plant::Plant(const model::Model& truth, const model::Model& nominal, const PlantOptions& options,
             Disturbance disturbance, const InitialState& initial)
    : truth_model_(truth),
      nominal_model_(nominal),
      options_(options),
      dt_(static_cast<double>(options.dt_ns) * 1e-9),
      disturbance_(std::move(disturbance)),
      data_(truth),
      nominal_data_(nominal),
      p_(initial.p),
      q_m_(initial.q_m),
      zeta_(initial.zeta),
      sensors_(options.sensors, options.sensor_seed, static_cast<double>(options.dt_ns) * 1e-9),
      actuators_(actuator_dynamics(options.actuators, static_cast<double>(options.dt_ns) * 1e-9)) {
  if (options_.dt_ns <= 0) throw std::invalid_argument("plant: dt must be > 0");
  if (!options_.tau_max.allFinite() || (options_.tau_max.array() <= 0.0).any()) {
    throw std::invalid_argument("plant: tau_max must be finite and > 0");
  }
  if (!std::isfinite(options_.safe_joint_damping) || options_.safe_joint_damping < 0) {
    throw std::invalid_argument("plant: safe_joint_damping must be >= 0");
  }
  const double n = initial.quat.norm();
  if (!initial.p.allFinite() || !initial.q_m.allFinite() || !initial.zeta.allFinite() ||
      !initial.quat.coeffs().allFinite() || n < 1e-9) {
    throw std::invalid_argument("plant: the initial state must be finite (and quat non-zero)");
  }
  quat_ = initial.quat.coeffs() / n;
  enter_state();
  if (sensors_.enabled()) sensors_.measure(state_, measured_);
}

void Plant::enter_state() {
  const Eigen::Quaterniond quat = to_quat(quat_);
  state_.p = p_;
  state_.quat = quat;
  state_.q_m = q_m_;
  state_.zeta = zeta_;
  const model::Vec3 rpy = model::euler_from_quaternion(quat);
  state_.q.head<3>() = p_;
  state_.q.segment<3>(3) = rpy;
  state_.q.tail<6>() = q_m_;
  velocity_q(quat, rpy, zeta_, state_.dq);

  // Stage 1 of the next RK4 step up to the solve: M, h and the factorisation at state k.
  model::update_kinematics(truth_model_, data_, p_, quat, q_m_);
  model::mass_matrix(truth_model_, data_);
  model::bias(truth_model_, data_, zeta_, disturbance_.current(), options_.terms);
  data_.ldlt.compute(data_.M);
  state_.kinetic_energy = model::kinetic_energy(data_, zeta_);
  state_.potential_energy = model::potential_energy(truth_model_, data_);
  state_.energy = state_.kinetic_energy + state_.potential_energy;
  state_.ee_position = data_.ee_position;
  state_.ee_quat = Eigen::Quaterniond(data_.ee_rotation);

  disturbance_.sample(state_.k, tau_ext_);
  truth_.k = state_.k;
  truth_.t_ns = state_.t_ns;
  truth_.tau_ext = tau_ext_;
  truth_.current = disturbance_.current();
  applied_ = false;
}

CommandStatus Plant::apply(const model::Vec12& tau) {
  model::Vec12 clamped;
  const CommandStatus status = saturate(tau, options_.tau_max, clamped);
  if (status == CommandStatus::kRejected) {
    ++counters_.rejected_commands;
    set_command(last_valid_, false);
    return status;
  }
  if (status == CommandStatus::kClamped) {
    ++counters_.tau_limit_violations;
    for (int i = 0; i < 12; ++i) {
      if (std::abs(tau(i)) > options_.tau_max(i))
        ++counters_.channel_violations[static_cast<std::size_t>(i)];
    }
  }
  last_valid_ = clamped;
  set_command(clamped, false);
  return status;
}

model::Vec12 Plant::safe_command() const {
  return plant::safe_command(zeta_.tail<6>(), options_.safe_joint_damping, options_.tau_max);
}

void Plant::apply_safe() { set_command(safe_command(), true); }

void Plant::set_command(const model::Vec12& tau, bool safe) {
  commanded_ = tau;
  if (actuators_.enabled) {
    tau_next_ = actuator_;
    actuator_step(actuators_, tau, tau_next_);
  } else {
    tau_next_ = tau;
  }
  safe_next_ = safe;
  applied_ = true;
  tau_total_ = tau_next_ + tau_ext_;
  // data_ still holds M, h and the factorisation at state k (enter_state).
  k1_.dzeta = data_.ldlt.solve(tau_total_ - data_.h);

  const Eigen::Quaterniond& quat = state_.quat;
  const model::Vec3 rpy = state_.q.segment<3>(3);
  if (options_.compute_truth) {
    acceleration_q(quat, rpy, zeta_, state_.dq, k1_.dzeta, truth_.ddq);
    // The nominal model (no current): tau_l = Mhat ddq + Hhat - T^T tau_applied.
    model::dynamics_q(nominal_model_, nominal_data_, state_.q, state_.dq);
    truth_.tau_q.noalias() = nominal_data_.T.transpose() * tau_next_;
    truth_.tau_lumped.noalias() = nominal_data_.M_q * truth_.ddq;
    if (actuators_.enabled) {
      truth_.tau_lumped += nominal_data_.H_q;
      truth_.tau_lumped.noalias() -= nominal_data_.T.transpose() * commanded_;
    } else {
      truth_.tau_lumped += nominal_data_.H_q - truth_.tau_q;
    }
  } else {
    model::Mat12 T;
    model::velocity_transform(state_.q, T);
    truth_.tau_q.noalias() = T.transpose() * tau_next_;
  }
}

void Plant::evaluate(const model::Vec3& p, const Vec4& quat, const model::Vec6& q_m,
                     const model::Vec12& zeta, Derivative& out) {
  const Eigen::Quaterniond qn = to_quat(quat).normalized();
  model::update_kinematics(truth_model_, data_, p, qn, q_m);
  model::mass_matrix(truth_model_, data_);
  model::bias(truth_model_, data_, zeta, disturbance_.current(), options_.terms);
  data_.ldlt.compute(data_.M);
  out.dzeta = data_.ldlt.solve(tau_total_ - data_.h);
  out.dp = data_.R[0] * zeta.head<3>();
  out.dquat = quat_rate(quat, zeta.segment<3>(3));
  out.dq_m = zeta.tail<6>();
}

void Plant::step() {
  if (!applied_) set_command(tau_next_, safe_next_);
  // Stage 1 at state k: dzeta from set_command, the kinematic rates from the state.
  k1_.dp = state_.quat.toRotationMatrix() * zeta_.head<3>();
  k1_.dquat = quat_rate(quat_, zeta_.segment<3>(3));
  k1_.dq_m = zeta_.tail<6>();

  const double h = dt_, h2 = 0.5 * dt_;
  evaluate(p_ + h2 * k1_.dp, quat_ + h2 * k1_.dquat, q_m_ + h2 * k1_.dq_m, zeta_ + h2 * k1_.dzeta,
           k2_);
  evaluate(p_ + h2 * k2_.dp, quat_ + h2 * k2_.dquat, q_m_ + h2 * k2_.dq_m, zeta_ + h2 * k2_.dzeta,
           k3_);
  evaluate(p_ + h * k3_.dp, quat_ + h * k3_.dquat, q_m_ + h * k3_.dq_m, zeta_ + h * k3_.dzeta, k4_);
  const double w = dt_ / 6.0;
  p_ += w * (k1_.dp + 2.0 * k2_.dp + 2.0 * k3_.dp + k4_.dp);
  quat_ += w * (k1_.dquat + 2.0 * k2_.dquat + 2.0 * k3_.dquat + k4_.dquat);
  quat_ /= quat_.norm();
  q_m_ += w * (k1_.dq_m + 2.0 * k2_.dq_m + 2.0 * k3_.dq_m + k4_.dq_m);
  zeta_ += w * (k1_.dzeta + 2.0 * k2_.dzeta + 2.0 * k3_.dzeta + k4_.dzeta);

  ++counters_.steps;
  if (safe_next_) ++counters_.safe_steps;
  counters_.tau_max_abs = counters_.tau_max_abs.cwiseMax(tau_next_.cwiseAbs());

  const model::Vec12 dq_prev = state_.dq;
  actuator_ = tau_next_;
  state_.tau_applied = tau_next_;
  state_.tau_commanded = commanded_;
  state_.safe_command = safe_next_;
  ++state_.k;
  state_.t_ns = static_cast<std::int64_t>(state_.k) * options_.dt_ns;
  enter_state();
  state_.ddq = (state_.dq - dq_prev) / dt_;
  if (sensors_.enabled()) sensors_.measure(state_, measured_);  // measured() is state_ otherwise
}

}  // namespace uvms::plant
