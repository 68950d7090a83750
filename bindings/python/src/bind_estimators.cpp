// Estimators: the Estimator interface (subclassable in Python) and the concrete estimators.
// Batch prediction runs with the GIL released.
#include <pamctl/dataset.hpp>
#include <pamctl/error.hpp>
#include <pamctl/estimators/estimator.hpp>
#include <pamctl/estimators/evaluation.hpp>
#include <pamctl/estimators/linear_estimator.hpp>
#include <pamctl/estimators/model_estimator.hpp>
#include <pamctl/estimators/training.hpp>

#include <Python.h>

#include <atomic>
#include <cmath>
#include <optional>

#include "common.hpp"

namespace pamctl::python {
namespace {

/// Trampoline for Python estimators. update() and lookback()/kind() are noexcept in C++; a
/// Python exception there is deferred to the caller of the loop (PendingError). predict()
/// defaults to streaming every run through update() (reset at each run start), so a Python
/// estimator only has to implement update() and reset().
class PyEstimator : public Estimator {
 public:
  using Estimator::update;  // the array overload's default maps onto update(const Sample&)
  Estimate update(const Sample& sample) noexcept override {
    return call_noexcept_override<Estimate>(static_cast<const Estimator*>(this), "Estimator",
                                            "update", Estimate{kNotMeasured, Status::kInvalidInput},
                                            sample);
  }
  void reset() noexcept override {
    call_noexcept_override_void(static_cast<const Estimator*>(this), "reset");
  }
  std::string_view kind() const noexcept override {
    // The returned view must outlive the call: keep the string in the object.
    kind_ = call_noexcept_override<std::string>(static_cast<const Estimator*>(this), nullptr,
                                                "kind", std::string("python"));
    return kind_;
  }
  std::size_t lookback() const noexcept override {
    return call_noexcept_override<std::size_t>(static_cast<const Estimator*>(this), nullptr,
                                               "lookback", std::size_t{1});
  }
  std::vector<double> predict(const Dataset& data) const override {
    {
      py::gil_scoped_acquire gil;
      py::function override = py::get_override(static_cast<const Estimator*>(this), "predict");
      if (override) return to_vector(override(data), "Estimator.predict()");
    }
    // The interface's const predict() must not disturb streaming state, but a Python
    // estimator's only state is its own: stream through it as a fresh run per run.
    auto* self = const_cast<PyEstimator*>(this);
    std::vector<double> out(data.rows(), kNotMeasured);
    PendingError::clear();
    for (const RunRange& run : data.runs()) {
      self->reset();
      for (std::size_t row = run.begin; row < run.end; ++row) {
        out[row] = self->update(data.sample(row)).length_mm;
        if (PendingError::any()) PendingError::rethrow_if_any();
      }
    }
    self->reset();
    return out;
  }
  void save(const std::string& path) const override {
    PYBIND11_OVERRIDE_PURE(void, Estimator, save, path);
  }
  std::vector<std::string> input_names() const override {
    PYBIND11_OVERRIDE(std::vector<std::string>, Estimator, input_names, );
  }
  std::vector<std::string> target_names() const override {
    PYBIND11_OVERRIDE(std::vector<std::string>, Estimator, target_names, );
  }

 private:
  mutable std::string kind_;
};

std::vector<double> column_or_nan(const py::object& obj, std::size_t n, const char* what) {
  if (obj.is_none()) return std::vector<double>(n, kNotMeasured);
  std::vector<double> v = to_vector(obj, what);
  if (v.size() != n)
    throw py::value_error(std::string(what) + ": expected " + std::to_string(n) + " values, got " +
                          std::to_string(v.size()));
  return v;
}

}  // namespace

void bind_estimators(py::module_& m) {
  def_fields(py::class_<Estimate>(m, "Estimate", "The output of one estimator update."))
      .def(py::init([](double length_mm, Status status) {
             return Estimate{length_mm, status};
           }),
           py::arg("length_mm") = kNotMeasured, py::arg("status") = Status::kOk)
      .def("__repr__", [](const Estimate& e) {
        return "Estimate(length_mm=" + std::to_string(e.length_mm) +
               ", status=" + to_string(e.status) + ")";
      });

  py::class_<Estimator, PyEstimator, std::shared_ptr<Estimator>>(
      m, "Estimator",
      "A length estimator. Subclass it in Python (call super().__init__()) and implement "
      "update(sample) -> Estimate and reset(); kind() (default 'python'), lookback() (default "
      "1), predict(dataset) (default: stream each run through update) and save(path) are "
      "optional.")
      .def(py::init<>())
      .def("update", py::overload_cast<const Sample&>(&Estimator::update), py::arg("sample"),
           "Feeds one sample, returns the estimate for it (streaming use).")
      .def("reset", &Estimator::reset, "Forgets all history; the next update starts a run.")
      .def("kind", [](const Estimator& e) { return std::string(e.kind()); })
      .def("lookback", &Estimator::lookback, "Samples of history each estimate uses.")
      .def(
          "predict",
          [](const Estimator& e, const Dataset& data) {
            std::vector<double> out;
            {
              py::gil_scoped_release release;
              out = e.predict(data);
            }
            return to_numpy(std::move(out));
          },
          py::arg("data"),
          "Offline estimates [mm] for every row of `data`, run by run (GIL released). "
          "DataError if an input column is missing.")
      .def(
          "update_many",
          [](Estimator& e, const py::handle& pressure_kpa, const py::object& fiber,
             const py::object& load_n, const py::object& length_mm, const py::object& time_s) {
            const std::vector<double> p = to_vector(pressure_kpa, "pressure_kpa");
            const std::size_t n = p.size();
            const std::vector<double> f = column_or_nan(fiber, n, "fiber");
            const std::vector<double> l = column_or_nan(load_n, n, "load_n");
            const std::vector<double> len = column_or_nan(length_mm, n, "length_mm");
            const std::vector<double> t = column_or_nan(time_s, n, "time_s");
            std::vector<double> est(n);
            py::array_t<std::uint8_t> status(static_cast<py::ssize_t>(n));
            auto st = status.mutable_unchecked<1>();
            PendingError::clear();
            {
              py::gil_scoped_release release;
              for (std::size_t i = 0; i < n; ++i) {
                Sample s;
                s.time_s = t[i];
                s.pressure_kpa = p[i];
                s.fiber = f[i];
                s.load_n = l[i];
                s.length_mm = len[i];
                const Estimate r = e.update(s);
                est[i] = r.length_mm;
                st(static_cast<py::ssize_t>(i)) = static_cast<std::uint8_t>(r.status);
              }
            }
            PendingError::rethrow_if_any();
            return py::make_tuple(to_numpy(std::move(est)), status);
          },
          py::arg("pressure_kpa"), py::arg("fiber"), py::arg("load_n") = py::none(),
          py::arg("length_mm") = py::none(), py::arg("time_s") = py::none(),
          "Streams arrays through update() in C++ (GIL released, no reset): returns "
          "(length_mm array, status codes as uint8; pamctl.Status(code) names them).")
      .def("save", &Estimator::save, py::arg("path"), "Writes the model file atomically (IoError).")
      .def("input_names", &Estimator::input_names,
           "Rig-log columns the model reads, in the order update_inputs() takes them.")
      .def("target_names", &Estimator::target_names,
           "Columns the model estimates; the first is Estimate.length_mm.")
      .def(
          "predict_targets",
          [](const Estimator& e, const Dataset& data) {
            std::vector<std::vector<double>> out;
            std::vector<std::string> names = e.target_names();
            {
              py::gil_scoped_release release;
              out = e.predict_targets(data);
            }
            py::dict d;
            for (std::size_t t = 0; t < out.size() && t < names.size(); ++t)
              d[py::str(names[t])] = to_numpy(std::move(out[t]));
            return d;
          },
          py::arg("data"),
          "Offline estimates of every target: {target name: array} (GIL released).")
      .def(
          "update_inputs",
          [](Estimator& e, const py::handle& inputs) {
            const std::vector<double> in = to_vector(inputs, "inputs");
            std::vector<double> out(std::max<std::size_t>(e.target_names().size(), 1),
                                    kNotMeasured);
            PendingError::clear();
            const Estimate r = e.update(in.data(), in.size(), out.data());
            PendingError::rethrow_if_any();
            return py::make_tuple(r, to_numpy(std::move(out)));
          },
          py::arg("inputs"),
          "Streaming update from the values of input_names() in order; returns (Estimate, "
          "array of every target's estimate).");

  py::class_<TruthEstimator, Estimator, std::shared_ptr<TruthEstimator>>(
      m, "TruthEstimator",
      "Passes the true length_mm through (loops without a model); INVALID_INPUT without it.")
      .def(py::init<>());
}

}  // namespace pamctl::python
