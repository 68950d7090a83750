// The antagonistic joint's physics against independent references: the static equilibrium at
// known pressures (solved here from the documented force law), the pretension, the energy
// balance of a free swing, the fiber's microbending under the cable tension; and the
// simulator's contract (determinism, parameter errors, bad commands).
#include <pamctl/sim/joint.hpp>
#include <pamctl/sim/joint_protocols.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <string>

#include <pamctl/error.hpp>

namespace pamctl {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kG0 = 9.80665;

/// Both muscles without braid friction and creep: the tension is a function of pressure and
/// length alone (the force law's elastic part).
JointSimulatorParams elastic_joint() {
  JointSimulatorParams p = JointSimulatorParams::paper();
  for (JointMuscleParams* m : {&p.flexor, &p.extensor}) {
    m->muscle.friction_weights = {0.0, 0.0, 0.0};
    m->muscle.creep_fraction = 0.0;
  }
  p.joint.encoder_resolution_deg = 0.0;
  return p;
}

/// The documented force law at a settled pressure, written out again here.
double elastic_tension(const JointMuscleParams& m, double p_kpa, double length_mm) {
  const double active = std::max(p_kpa - m.muscle.threshold_kpa, 0.0);
  const double unloaded =
      m.muscle.rest_length_mm -
      m.muscle.max_contraction_mm * (1.0 - std::exp(-active / m.muscle.saturation_kpa));
  const double k = m.stiffness_vented_n_per_mm + m.stiffness_per_kpa * p_kpa;
  return std::max(0.0, k * (length_mm - unloaded));
}

struct Geometry {
  double flexor_mm;
  double extensor_mm;
};
Geometry cable_lengths(const JointSimulatorParams& p, double angle_rad) {
  const double r = p.joint.pulley_radius_mm;
  const double lf =
      p.flexor.muscle.rest_length_mm + p.joint.pretension_n / p.flexor.stiffness_vented_n_per_mm;
  const double le = p.extensor.muscle.rest_length_mm +
                    p.joint.pretension_n / p.extensor.stiffness_vented_n_per_mm;
  return {lf - r * angle_rad, le + r * angle_rad};
}

double gravity_moment(const JointSimulatorParams& p, double payload_n) {
  return p.joint.gravity_m_s2 *
         (p.joint.link_mass_kg * p.joint.link_com_m + payload_n / kG0 * p.joint.payload_arm_m);
}

/// The static angle at pressures (pf, pe): the root of the net torque, by bisection.
double equilibrium_angle_rad(const JointSimulatorParams& p, double pf, double pe, double payload) {
  const double r_m = p.joint.pulley_radius_mm / 1000.0;
  auto torque = [&](double a) {
    const Geometry g = cable_lengths(p, a);
    return r_m * (elastic_tension(p.flexor, pf, g.flexor_mm) -
                  elastic_tension(p.extensor, pe, g.extensor_mm)) -
           p.joint.spring_n_m_per_rad * a - gravity_moment(p, payload) * std::cos(a);
  };
  double lo = p.joint.min_angle_deg * kPi / 180.0, hi = p.joint.max_angle_deg * kPi / 180.0;
  EXPECT_GT(torque(lo), 0.0) << "the equilibrium must lie between the stops";
  EXPECT_LT(torque(hi), 0.0) << "the equilibrium must lie between the stops";
  for (int k = 0; k < 200; ++k) {
    const double mid = 0.5 * (lo + hi);
    (torque(mid) > 0.0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

TEST(JointSimulator, SettlesAtTheStaticEquilibriumOfKnownPressures) {
  const JointSimulatorParams p = elastic_joint();
  struct Case {
    double pf, pe, payload;
  };
  for (const Case c : {Case{150, 150, 0.0}, Case{250, 60, 1.0}, Case{80, 220, 0.5},
                       Case{300, 120, 2.0}, Case{200, 200, 1.5}}) {
    SCOPED_TRACE("pf " + std::to_string(c.pf) + " pe " + std::to_string(c.pe) + " payload " +
                 std::to_string(c.payload));
    JointSimulator joint(p, 3);
    joint.set_load(c.payload);
    joint.reset(3);
    for (int k = 0; k < 400; ++k) (void)joint.step({c.pf, c.pe}, 0.1);  // 40 s: settled
    const double expected = equilibrium_angle_rad(p, c.pf, c.pe, c.payload);
    EXPECT_NEAR(joint.true_angle_deg(), expected * 180.0 / kPi, 1e-6);
    EXPECT_NEAR(joint.true_velocity_deg_s(), 0.0, 1e-6);
    const Geometry g = cable_lengths(p, expected);
    EXPECT_NEAR(joint.true_tension_n(JointMuscle::kFlexor),
                elastic_tension(p.flexor, c.pf, g.flexor_mm), 1e-6);
    EXPECT_NEAR(joint.true_tension_n(JointMuscle::kExtensor),
                elastic_tension(p.extensor, c.pe, g.extensor_mm), 1e-6);
    EXPECT_NEAR(joint.true_length_mm(JointMuscle::kFlexor), g.flexor_mm, 1e-6);
  }
}

TEST(JointSimulator, VentedMusclesHoldTheLinkAtZeroWithThePretension) {
  JointSimulatorParams p = JointSimulatorParams::paper();  // friction and creep on
  p.joint.gravity_m_s2 = 0.0;
  for (double pretension : {0.5, 1.0, 4.0}) {
    p.joint.pretension_n = pretension;
    JointSimulator joint(p, 1);
    EXPECT_NEAR(joint.true_angle_deg(), 0.0, 1e-9);
    EXPECT_NEAR(joint.true_tension_n(JointMuscle::kFlexor), pretension, 1e-9);
    EXPECT_NEAR(joint.true_tension_n(JointMuscle::kExtensor), pretension, 1e-9);
    for (int k = 0; k < 100; ++k) (void)joint.step({0.0, 0.0}, 0.1);
    EXPECT_NEAR(joint.true_angle_deg(), 0.0, 1e-9);
    EXPECT_NEAR(joint.true_tension_n(JointMuscle::kFlexor), pretension, 1e-9);
  }
  // With gravity, the vented link rests where the pretensioned cables balance its weight
  // (friction and creep hold no offset at rest), and a heavy payload hangs it on its stop.
  p = JointSimulatorParams::paper();
  JointSimulator joint(p, 1);
  joint.set_load(2.0);
  joint.reset(1);
  EXPECT_NEAR(joint.true_angle_deg(), equilibrium_angle_rad(p, 0.0, 0.0, 2.0) * 180.0 / kPi, 1e-9);
  EXPECT_LT(joint.true_angle_deg(), -10.0);
  joint.set_load(8.0);
  joint.reset(1);
  EXPECT_DOUBLE_EQ(joint.true_angle_deg(), p.joint.min_angle_deg);
}

/// Kinetic + gravitational + elastic energy of the link and both muscles at settled pressures.
double mechanical_energy(const JointSimulator& joint, const JointSimulatorParams& p, double pf,
                         double pe, double payload) {
  const double a = joint.true_angle_deg() * kPi / 180.0;
  const double w = joint.true_velocity_deg_s() * kPi / 180.0;
  const double inertia = p.joint.inertia_kg_m2 + payload / kG0 * std::pow(p.joint.payload_arm_m, 2);
  const Geometry g = cable_lengths(p, a);
  auto elastic = [](const JointMuscleParams& m, double pk, double l) {
    const double t = elastic_tension(m, pk, l);
    const double k = m.stiffness_vented_n_per_mm + m.stiffness_per_kpa * pk;
    return 0.5 * t * t / k / 1000.0;  // N mm -> J
  };
  return 0.5 * inertia * w * w + gravity_moment(p, payload) * std::sin(a) +
         elastic(p.flexor, pf, g.flexor_mm) + elastic(p.extensor, pe, g.extensor_mm);
}

TEST(JointSimulator, AFreeSwingKeepsItsEnergyAndViscousFrictionTakesWhatItDissipates) {
  JointSimulatorParams p = elastic_joint();
  p.joint.viscous_n_m_s_per_rad = 0.0;
  const double pf = 220, pe = 120, payload = 1.0;
  const double h = 1.0 / p.internal_rate_hz;
  {
    JointSimulator joint(p, 5);
    joint.set_load(payload);
    joint.reset(5);
    // Pressures rise in a few tenths of a second and then stay: from 10 s on the system is
    // conservative, and the link swings about its new equilibrium.
    for (int k = 0; k < 100; ++k) (void)joint.step({pf, pe}, 0.1);
    const double e0 = mechanical_energy(joint, p, pf, pe, payload);
    double lo = 1e9, hi = -1e9, swing = 0.0;
    for (int k = 0; k < 10000; ++k) {
      (void)joint.step({pf, pe}, h);
      const double e = mechanical_energy(joint, p, pf, pe, payload);
      lo = std::min(lo, e);
      hi = std::max(hi, e);
      swing = std::max(swing, std::abs(joint.true_velocity_deg_s()));
    }
    ASSERT_GT(swing, 10.0) << "the link must be swinging for the test to mean anything";
    const double kinetic =
        0.5 * (p.joint.inertia_kg_m2 + payload / kG0 * 0.01) * std::pow(swing * kPi / 180.0, 2);
    // Symplectic Euler keeps the energy within O(h omega) of its value, without drift.
    EXPECT_LT(hi - lo, 0.02 * kinetic) << "e0 " << e0;
    EXPECT_NEAR(0.5 * (hi + lo), e0, 0.02 * kinetic);
  }
  {
    // Lightly damped, at rest under a payload; the payload lightened at once: the link swings
    // up about its new equilibrium, and what it loses is what the viscous friction took.
    p.joint.viscous_n_m_s_per_rad = 0.004;
    JointSimulator joint(p, 5);
    joint.set_load(payload);
    joint.reset(5);
    for (int k = 0; k < 300; ++k) (void)joint.step({pf, pe}, 0.1);
    const double light = 0.2;
    joint.set_load(light);
    const double e1 = mechanical_energy(joint, p, pf, pe, light);
    double dissipated = 0.0, swing = 0.0;
    double w_prev = joint.true_velocity_deg_s() * kPi / 180.0;
    for (int k = 0; k < 3000; ++k) {
      (void)joint.step({pf, pe}, h);
      const double w = joint.true_velocity_deg_s() * kPi / 180.0;
      dissipated += p.joint.viscous_n_m_s_per_rad * w_prev * w * h;
      w_prev = w;
      swing = std::max(swing, std::abs(w));
    }
    const double e2 = mechanical_energy(joint, p, pf, pe, light);
    ASSERT_GT(swing, 0.5) << "the link must swing for the test to mean anything";
    ASSERT_GT(e1 - e2, 1e-4) << "the swing must lose energy for the test to mean anything";
    EXPECT_NEAR(e1 - e2, dissipated, 0.03 * (e1 - e2));
  }
}

TEST(JointSimulator, EachFiberReadsItsCableTension) {
  // No macrobending, drift, noise or ADC: a fiber's output is its microbending alone, which
  // the documented FiberParams law gives from the tension and the settled pressure.
  JointSimulatorParams p = elastic_joint();
  for (JointMuscleParams* m : {&p.flexor, &p.extensor}) {
    m->fiber.macro_gain_db = 0.0;
    m->fiber.led_drift_fraction = 0.0;
    m->fiber.detector_noise_v = 0.0;
    m->fiber.adc_bits = 0;
  }
  const double pf = 240, pe = 90;
  double last_tension = -1.0, last_v = 1e9;
  for (double payload : {0.5, 1.0, 2.0}) {
    JointSimulator joint(p, 2);
    joint.set_load(payload);
    joint.reset(2);
    JointSample s;
    for (int k = 0; k < 1500; ++k) s = joint.step({pf, pe}, 0.1);  // 150 s: creep settled
    const FiberParams& f = p.flexor.fiber;
    // The pressure rose monotonically: each play operator lags it by its half-width.
    double ph = (1.0 - f.micro_weights[0] - f.micro_weights[1] - f.micro_weights[2]) * pf;
    for (std::size_t i = 0; i < kHysteresisElements; ++i)
      ph += f.micro_weights[i] * std::max(pf - f.micro_play_kpa[i], 0.0);
    const double t = joint.true_tension_n(JointMuscle::kFlexor);
    const double rel = ph / f.reference_pressure_kpa;
    const double db = f.load_gain_db_per_n * t / (1.0 + t / f.load_saturation_n) *
                          (1.0 + f.load_pressure_coupling * rel) +
                      f.pressure_gain_db * std::pow(rel, f.pressure_exponent);
    EXPECT_NEAR(s.muscle[0].fiber, f.led_volts * std::pow(10.0, -db / 10.0), 1e-9)
        << "payload " << payload;
    // A heavier payload pulls the flexor harder, and its fiber loses more light.
    EXPECT_GT(t, last_tension);
    EXPECT_LT(s.muscle[0].fiber, last_v);
    last_tension = t;
    last_v = s.muscle[0].fiber;
  }
}

TEST(JointSimulator, CoContractionStiffensTheJoint) {
  // The same angle at two co-contraction levels; a small torque step moves the stiffer joint
  // less: the point of an antagonistic pair.
  const JointSimulatorParams p = elastic_joint();
  auto deflection = [&](double mean) {
    JointSimulator joint(p, 1);
    joint.set_load(0.0);
    joint.reset(1);
    for (int k = 0; k < 300; ++k) (void)joint.step({mean, mean}, 0.1);
    const double a0 = joint.true_angle_deg();
    joint.set_load(0.5);
    for (int k = 0; k < 300; ++k) (void)joint.step({mean, mean}, 0.1);
    return a0 - joint.true_angle_deg();
  };
  const double soft = deflection(80.0), stiff = deflection(250.0);
  EXPECT_GT(soft, 0.0);
  EXPECT_LT(stiff, 0.6 * soft);
}

TEST(JointSimulator, IsDeterministicAndSeedsEachMusclesNoiseApart) {
  auto run = [](std::uint64_t seed) {
    JointSimulator joint(JointSimulatorParams::paper(), seed);
    std::vector<double> out;
    for (int k = 0; k < 200; ++k) {
      const JointSample s = joint.step({150.0 + 100.0 * std::sin(0.05 * k), 120.0}, 0.01);
      out.insert(out.end(), {s.angle_deg, s.muscle[0].pressure_kpa, s.muscle[0].fiber,
                             s.muscle[1].pressure_kpa, s.muscle[1].fiber, s.muscle[1].load_n});
    }
    return out;
  };
  EXPECT_EQ(run(4), run(4));
  EXPECT_NE(run(4), run(5));
  JointSimulator joint(JointSimulatorParams::paper(), 4);
  const JointSample s = joint.step({0.0, 0.0}, 0.01);
  EXPECT_NE(s.muscle[0].pressure_kpa - joint.true_pressure_kpa(JointMuscle::kFlexor),
            s.muscle[1].pressure_kpa - joint.true_pressure_kpa(JointMuscle::kExtensor))
      << "the two pressure sensors must have their own noise";
}

TEST(JointSimulator, BadCommandsVentAndBadStepsOnlySample) {
  JointSimulator joint(JointSimulatorParams::paper(), 1);
  for (int k = 0; k < 50; ++k) (void)joint.step({200.0, 200.0}, 0.1);
  const double t = joint.time_s();
  JointSample s = joint.step({200.0, 200.0}, std::nan(""));
  EXPECT_EQ(joint.time_s(), t);
  EXPECT_EQ(s.time_s, t);
  s = joint.step({std::nan(""), 1e9}, 0.1);
  EXPECT_EQ(s.muscle[0].command_kpa, 0.0);
  EXPECT_EQ(s.muscle[1].command_kpa,
            JointSimulatorParams::paper().extensor.regulator.max_pressure_kpa);
  EXPECT_THROW(joint.set_load(-1.0), ConfigError);
  EXPECT_THROW(joint.set_load(std::nan("")), ConfigError);
}

TEST(JointSimulatorParams, ErrorsNameTheFieldOnTheJoint) {
  auto message = [](const std::function<void(JointSimulatorParams&)>& edit) -> std::string {
    JointSimulatorParams p = JointSimulatorParams::paper();
    edit(p);
    try {
      p.validate();
    } catch (const ConfigError& e) {
      return e.field() + " | " + e.what();
    }
    return "accepted";
  };
  EXPECT_EQ(message([](JointSimulatorParams&) {}), "accepted");
  EXPECT_NE(message([](auto& p) {
              p.extensor.regulator.dead_time_s = 2.0;
            }).find("JointSimulatorParams.extensor.regulator.dead_time_s"),
            std::string::npos);
  EXPECT_NE(message([](auto& p) {
              p.flexor.muscle.friction_play_mm[1] = -1.0;
            }).find("JointSimulatorParams.flexor.muscle.friction_play_mm[1]"),
            std::string::npos);
  EXPECT_NE(message([](auto& p) {
              p.flexor.muscle.creep_fraction = 1.0;
            }).find("JointSimulatorParams.flexor.muscle.creep_fraction"),
            std::string::npos);
  EXPECT_NE(message([](auto& p) {
              p.extensor.stiffness_vented_n_per_mm = 0.0;
            }).find("JointSimulatorParams.extensor.stiffness_vented_n_per_mm"),
            std::string::npos);
  EXPECT_NE(message([](auto& p) {
              p.joint.max_angle_deg = p.joint.min_angle_deg;
            }).find("JointSimulatorParams.joint.max_angle_deg"),
            std::string::npos);
  EXPECT_NE(message([](auto& p) {
              p.joint.pulley_radius_mm = 60.0;
            }).find("JointSimulatorParams.joint.pulley_radius_mm"),
            std::string::npos);
  EXPECT_NE(message([](auto& p) {
              p.joint.inertia_kg_m2 = 1e-7;
            }).find("JointSimulatorParams.internal_rate_hz"),
            std::string::npos);
  EXPECT_THROW(JointSimulator(([] {
                 JointSimulatorParams p = JointSimulatorParams::paper();
                 p.joint.gravity_m_s2 = -1.0;
                 return p;
               })()),
               ConfigError);
}

TEST(JointProtocols, TheDifferenceFollowsThePatternAndTheMeanWandersWithinItsBand) {
  const double rate = 10.0;
  for (Pattern pat : {Pattern::kStep, Pattern::kTriangle, Pattern::kRandom, Pattern::kManual}) {
    SCOPED_TRACE(to_string(pat));
    const std::vector<double> u = command_profile(pat, 60.0, rate, 9);
    const JointProfile j = joint_command_profile(pat, 60.0, rate, 9);
    ASSERT_EQ(j.flexor_kpa.size(), u.size());
    double mean_lo = 1e9, mean_hi = -1e9;
    for (std::size_t k = 0; k < u.size(); ++k) {
      const double f = j.flexor_kpa[k], e = j.extensor_kpa[k];
      EXPECT_GE(std::min(f, e), 0.0);
      EXPECT_LE(std::max(f, e), kPatternMaxKpa);
      if (f > 0.0 && e > 0.0 && f < kPatternMaxKpa && e < kPatternMaxKpa) {  // not clamped
        EXPECT_NEAR(f - e, (u[k] - 150.0) * 4.0 / 3.0, 1e-9);
        mean_lo = std::min(mean_lo, 0.5 * (f + e));
        mean_hi = std::max(mean_hi, 0.5 * (f + e));
      }
    }
    EXPECT_GE(mean_lo, 100.0);
    EXPECT_LE(mean_hi, 200.0);
    EXPECT_GT(mean_hi - mean_lo, 10.0) << "the co-contraction must vary";
  }
}

TEST(JointProtocols, ASetIsTheRunsOfTheSingleRigsSetWithPayloads) {
  JointSimulateOptions o;
  o.rate_hz = 5.0;
  o.rest_s = 1.0;
  const Dataset d = simulate_joint_set(ProtocolSet::kTest, o);
  const std::vector<RunSpec> runs = protocol_runs(ProtocolSet::kTest);
  ASSERT_EQ(d.runs().size(), runs.size());
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const RunRange r = d.runs()[i];
    EXPECT_EQ(d.text("pattern")[r.begin], to_string(runs[i].pattern));
    EXPECT_EQ(d.numeric("payload_n")[r.begin], runs[i].load_n);
    EXPECT_EQ(r.size(), static_cast<std::size_t>(run_duration_s(runs[i].pattern) * 5.0));
  }
  // Heavier payloads pull the link lower on the same pattern (the step runs: same commands).
  auto mean_angle = [&](std::size_t run) {
    const RunRange r = d.runs()[run];
    double s = 0.0;
    for (std::size_t k = r.begin; k < r.end; ++k) s += d.numeric("angle_deg")[k];
    return s / static_cast<double>(r.size());
  };
  EXPECT_GT(mean_angle(0), mean_angle(1));
  EXPECT_GT(mean_angle(1), mean_angle(2));
  JointSimulateOptions bad;
  bad.rate_hz = 5000.0;
  EXPECT_THROW(simulate_joint_set(ProtocolSet::kTest, bad), ConfigError);
}

}  // namespace
}  // namespace pamctl
