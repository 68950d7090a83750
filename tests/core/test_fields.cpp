// The field lists of the settings structs (include/pamctl/fields.hpp). A toy struct pins the
// facility's messages; then, for every listed struct, checks generated from its own list: each
// end of each range is refused just outside and accepted at a closed end, NaN and infinity are
// refused where the list does not allow them. A range added to a list is tested at once.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <type_traits>

#include <pamctl/board/calibration.hpp>
#include <pamctl/controllers/closed_loop.hpp>
#include <pamctl/controllers/mpc.hpp>
#include <pamctl/controllers/pid.hpp>
#include <pamctl/controllers/plant_model.hpp>
#include <pamctl/controllers/reference.hpp>
#include <pamctl/controllers/safety.hpp>
#include <pamctl/error.hpp>
#include <pamctl/estimators/model_estimator.hpp>
#include <pamctl/estimators/nn.hpp>
#include <pamctl/estimators/training.hpp>
#include <pamctl/fields.hpp>
#include <pamctl/sim/protocols.hpp>
#include <pamctl/sim/simulator.hpp>
#include <pamctl/transport/nodes.hpp>

namespace pamctl {
namespace {

struct Toy {
  double rate_hz = 10.0;
  int count = 5;
  double low = 1.0;
  double high = 2.0;
  double rate = 1.0;
  bool flag = false;
  [[nodiscard]] static auto fields_in(RangeNotation n) {
    return field_list<Toy>("Toy", n,
                           field("rate_hz", &Toy::rate_hz, "Hz", "a rate").min(0.1).max(1000.0),
                           field("count", &Toy::count, "", "a count").min(2).max(40),
                           field("low", &Toy::low, "", "finite"),
                           field("high", &Toy::high, "mm", "above low")
                               .above([](const Toy& t) { return t.low; }, "low")
                               .below(100.0),
                           field("rate", &Toy::rate, "", "a limit").above(0.0).infinity_allowed(),
                           field("flag", &Toy::flag, "", "listed for its name"));
  }
  [[nodiscard]] static auto fields() { return fields_in(RangeNotation::kInequality); }
};

// The message of the first field out of range of `t` in notation `n`.
std::string message(const Toy& t, RangeNotation n) {
  std::string text;
  Toy::fields_in(n).for_each([&](const auto& f) {
    using T = typename std::decay_t<decltype(f)>::Type;
    if constexpr (!std::is_same_v<T, bool> && std::is_arithmetic_v<T>) {
      const auto v = static_cast<double>(t.*(f.member));
      if (text.empty() && !fields_detail::in_range(f, t, v))
        text = std::string(f.name) + ": " + out_of_range_text(f, t, v, n);
    }
  });
  return text;
}

TEST(Fields, MessagesNameTheValueAndTheRangeInTheStructsNotation) {
  Toy t;
  t.rate_hz = 0.0;
  EXPECT_EQ(message(t, RangeNotation::kInequality),
            "rate_hz: got 0, expected 0.1 <= rate_hz <= 1000 Hz");
  EXPECT_EQ(message(t, RangeNotation::kEllipsis), "rate_hz: got 0, expected 0.1 ... 1000 Hz");
  EXPECT_EQ(message(t, RangeNotation::kInterval), "rate_hz: expected [0.1, 1000] Hz, found 0");
  t = {};
  t.count = 1;
  EXPECT_EQ(message(t, RangeNotation::kInterval), "count: expected 2..40, found 1");
  EXPECT_EQ(message(t, RangeNotation::kEllipsis), "count: got 1, expected 2 ... 40");
  t = {};
  t.low = std::numeric_limits<double>::infinity();
  EXPECT_EQ(message(t, RangeNotation::kEllipsis), "low: got inf, expected a finite value");
  t = {};
  t.high = 0.5;
  EXPECT_EQ(message(t, RangeNotation::kInequality), "high: got 0.5, expected low < high < 100 mm");
  EXPECT_EQ(message(t, RangeNotation::kInterval), "high: expected (low, 100) mm, found 0.5");
  t = {};
  t.rate = std::nan("");
  EXPECT_EQ(message(t, RangeNotation::kEllipsis), "rate: got nan, expected > 0 (inf: no limit)");
  t.rate = std::numeric_limits<double>::infinity();
  EXPECT_EQ(message(t, RangeNotation::kEllipsis), "");
}

TEST(Fields, NamesAndDocsComeFromTheList) {
  EXPECT_EQ(field_names<Toy>(),
            (std::vector<std::string>{"rate_hz", "count", "low", "high", "rate", "flag"}));
  const auto list = Toy::fields();
  EXPECT_EQ(field_doc(std::get<0>(list.list), list.notation),
            "a rate; allowed: 0.1 <= rate_hz <= 1000 Hz");
  EXPECT_EQ(field_doc(std::get<5>(list.list), list.notation), "listed for its name");
}

// True if `v` is a value of T (whole and in range for integers).
template <class T>
bool representable(double v) {
  if constexpr (std::is_integral_v<T>)
    return v == std::floor(v) && v >= static_cast<double>(std::numeric_limits<T>::lowest()) &&
           v <= static_cast<double>(std::numeric_limits<T>::max());
  return true;
}

// The value just outside a closed end (one whole step for integers) or at an open end.
template <class T, class S>
double outside(const Bound<S>& b, const S& s, double direction) {
  const double at = b.at(s);
  if (b.kind == Bound<S>::Kind::kOpen) return at;
  if constexpr (std::is_integral_v<T>) return at + direction;
  return std::nextafter(at, direction * std::numeric_limits<double>::infinity());
}

// `Error`: what validate() throws, ConfigError("Struct.field") for a settings struct,
// ModelError(file, key path) for a struct kept in a file (validate_file_fields()).
template <class S, class Error = ConfigError>
void expect_list_enforced_by_validate(const S& defaults = S{}) {
  ASSERT_NO_THROW(defaults.validate());
  const auto list = S::fields();
  list.for_each([&](const auto& f) {
    using T = typename std::decay_t<decltype(f)>::Type;
    if constexpr (std::is_arithmetic_v<T> && !std::is_same_v<T, bool>) {
      if (f.ok != nullptr) return;  // a predicate: its struct's own tests cover it
      if (f.any_value_ok) return;   // any value
      const bool in_file = std::is_same_v<Error, ModelError> && f.json_key != nullptr;
      const std::string name =
          in_file ? std::string(f.json_key) : std::string(list.struct_name) + "." + f.name;
      const auto with = [&](double v) {
        S s = defaults;
        s.*(f.member) = static_cast<T>(v);
        return s;
      };
      const auto refused = [&](double v, const char* what) {
        if (!representable<T>(v)) return;
        try {
          with(v).validate();
          ADD_FAILURE() << name << " = " << v << " (" << what << ") accepted";
        } catch (const Error& e) {
          EXPECT_EQ(e.field(), name) << what << ": " << e.what();
        }
      };
      // A closed end belongs to the field's range; another field may still object (at
      // ReferenceSettings.min_mm = 200, max_mm must lie above it).
      const auto accepted = [&](double v, const char* what) {
        if (!representable<T>(v)) return;
        try {
          with(v).validate();
        } catch (const Error& e) {
          EXPECT_NE(e.field(), name) << name << " = " << v << " (" << what << "): " << e.what();
        }
      };
      using Kind = typename Bound<S>::Kind;
      if (f.lo.kind != Kind::kNone) {
        refused(outside<T>(f.lo, defaults, -1.0), "below the lower end");
        if (f.lo.kind == Kind::kClosed) accepted(f.lo.at(defaults), "at the lower end");
      }
      if (f.hi.kind != Kind::kNone) {
        refused(outside<T>(f.hi, defaults, 1.0), "above the upper end");
        if (f.hi.kind == Kind::kClosed) accepted(f.hi.at(defaults), "at the upper end");
      }
      if constexpr (std::is_floating_point_v<T>) {
        refused(std::numeric_limits<double>::quiet_NaN(), "NaN");
        if (!f.infinity_ok) {
          refused(std::numeric_limits<double>::infinity(), "inf");
          refused(-std::numeric_limits<double>::infinity(), "-inf");
        }
      }
    }
  });
}

TEST(Fields, EveryListedRangeIsEnforcedByValidateAtBothEnds) {
  expect_list_enforced_by_validate<SafetySettings>();
  expect_list_enforced_by_validate<ClosedLoopSettings>();
  expect_list_enforced_by_validate<ReferenceSettings>();
  expect_list_enforced_by_validate<MpcSettings>();
  expect_list_enforced_by_validate<PidGains>();
  expect_list_enforced_by_validate<IdentifySettings>();
  expect_list_enforced_by_validate<TrainSettings>();
  expect_list_enforced_by_validate<SensorCheckSettings>();
  expect_list_enforced_by_validate<SimulateOptions>();
  expect_list_enforced_by_validate<transport::ControlNodeSettings>();
  expect_list_enforced_by_validate<nn::TrainOptions>();
  expect_list_enforced_by_validate<board::CalibrationSettings>();
  expect_list_enforced_by_validate<PlantModel, ModelError>(PlantModel::nominal());
  expect_list_enforced_by_validate<RegulatorParams>();
  expect_list_enforced_by_validate<MuscleParams>();
  expect_list_enforced_by_validate<FiberParams>();
  expect_list_enforced_by_validate<SensorParams>();
  expect_list_enforced_by_validate<SimulatorParams>();
  expect_list_enforced_by_validate<nn::NetworkSpec>();
  // NetworkSpec's predicate: the engine's BatchNorm epsilon only.
  nn::NetworkSpec spec;
  spec.batchnorm_eps = 1e-3;
  try {
    spec.validate();
    ADD_FAILURE() << "batchnorm_eps 1e-3 accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "NetworkSpec.batchnorm_eps");
    EXPECT_NE(std::string(e.what()).find("expected 1e-05 (fold other epsilons into "
                                         "bn.running_var), found 0.001"),
              std::string::npos)
        << e.what();
  }
}

// TrainSettings reaches the network's trainer through the fields the two lists share by name:
// a field renamed on one side only is no longer copied, and this count says so.
TEST(Fields, TrainSettingsCarryTheirSharedFieldsIntoTheTrainOptions) {
  TrainSettings s;
  s.epochs = 7;
  s.batch = 9;
  s.lr = 3e-3;
  s.beta1 = 0.8;
  s.beta2 = 0.99;
  s.val_split = 0.2;
  s.patience = 4;
  s.lr_min = 1e-5;
  s.seed = 11;
  s.threads = 3;
  nn::TrainOptions o;
  EXPECT_EQ(copy_same_fields(s, o), 10u);
  EXPECT_EQ(o.epochs, 7);
  EXPECT_EQ(o.batch, 9);
  EXPECT_EQ(o.lr, 3e-3);
  EXPECT_EQ(o.beta1, 0.8);
  EXPECT_EQ(o.beta2, 0.99);
  EXPECT_EQ(o.val_split, 0.2);
  EXPECT_EQ(o.patience, 4);
  EXPECT_EQ(o.lr_min, 1e-5);
  EXPECT_EQ(o.seed, 11u);
  EXPECT_EQ(o.threads, 3);
}

}  // namespace
}  // namespace pamctl
