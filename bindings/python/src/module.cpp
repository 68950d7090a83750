// The compiled half of the `pamctl` Python package (imported as pamctl._pamctl; the package's
// __init__.py re-exports everything).
#include "common.hpp"

#include <mutex>

namespace pamctl::python {

py::array_t<double> to_numpy(std::vector<double>&& values) {
  auto* owned = new std::vector<double>(std::move(values));
  py::capsule free_when_done(owned, [](void* p) { delete static_cast<std::vector<double>*>(p); });
  return py::array_t<double>(static_cast<py::ssize_t>(owned->size()), owned->data(),
                             free_when_done);
}

std::vector<double> to_vector(const py::handle& obj, const char* what) {
  auto arr = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(obj);
  if (!arr) throw py::type_error(std::string(what) + ": expected a 1-D array of numbers");
  if (arr.ndim() != 1)
    throw py::value_error(std::string(what) + ": expected a 1-D array, got " +
                          std::to_string(arr.ndim()) + " dimensions");
  return std::vector<double>(arr.data(), arr.data() + arr.size());
}

namespace {
std::mutex pending_mutex;
std::exception_ptr pending;  // guarded by pending_mutex
bool pending_flag = false;   // guarded by pending_mutex
}  // namespace

void PendingError::store_current() noexcept {
  std::lock_guard<std::mutex> lock(pending_mutex);
  if (!pending_flag) {
    pending = std::current_exception();
    pending_flag = true;
  }
}

bool PendingError::any() noexcept {
  std::lock_guard<std::mutex> lock(pending_mutex);
  return pending_flag;
}

void PendingError::rethrow_if_any() {
  std::exception_ptr e;
  {
    std::lock_guard<std::mutex> lock(pending_mutex);
    e = std::move(pending);
    pending = nullptr;
    pending_flag = false;
  }
  if (e) std::rethrow_exception(e);
}

void PendingError::clear() noexcept {
  std::exception_ptr e;
  {
    std::lock_guard<std::mutex> lock(pending_mutex);
    e = std::move(pending);
    pending = nullptr;
    pending_flag = false;
  }
}

}  // namespace pamctl::python

PYBIND11_MODULE(_pamctl, m) {
  using namespace pamctl::python;
  m.doc() =
      "pamctl: length estimation and closed-loop control of smart pneumatic artificial muscles "
      "(compiled core; use the `pamctl` package).";
  bind_errors(m);
  bind_core(m);
  bind_plant(m);
  bind_sim(m);
  bind_estimators(m);
  bind_training(m);
  bind_controllers(m);
  bind_loop(m);
}
