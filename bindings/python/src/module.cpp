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

namespace {

// The read-write fields of a bound struct (def_readwrite: a property with a setter), in the
// order they were bound.
std::vector<std::string> fields_of(const py::handle& type) {
  const py::object property = py::module_::import("builtins").attr("property");
  std::vector<std::string> fields;
  for (const auto& item : type.attr("__dict__").attr("items")()) {
    const auto kv = item.cast<py::tuple>();
    if (py::isinstance(kv[1], property) && !kv[1].attr("fset").is_none())
      fields.push_back(kv[0].cast<std::string>());
  }
  return fields;
}

// `Name(field=value, ...)` over every read-write field; nested structs show their own repr.
std::string fields_repr(const py::object& self) {
  const py::handle type = py::type::handle_of(self);
  std::string s = type.attr("__name__").cast<std::string>() + "(";
  const char* sep = "";
  for (const std::string& f : fields_of(type)) {
    s += sep + f + "=" + py::repr(self.attr(f.c_str())).cast<std::string>();
    sep = ", ";
  }
  return s + ")";
}

}  // namespace

// Every settings struct (a class with read-write fields and no __repr__ of its own) gets
// fields_repr: one helper instead of a hand-written repr per struct, so none can miss a field.
void add_field_reprs(py::module_& m) {
  for (const auto& item : m.attr("__dict__").attr("values")()) {
    if (!py::isinstance<py::type>(item)) continue;
    const py::handle type = item;
    if (type.attr("__dict__").contains("__repr__") || fields_of(type).empty()) continue;
    type.attr("__repr__") =
        py::cpp_function(&fields_repr, py::name("__repr__"), py::is_method(type));
  }
}

}  // namespace pamctl::python

namespace pamctl::python {
void bind_mpc(py::module_& m);  // bind_mpc.cpp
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
  bind_joint_loop(m);
  bind_mpc(m);
  bind_transport(m);
  add_field_reprs(m);
}
