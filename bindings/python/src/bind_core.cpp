// Core types: Status, Sample, Dataset (to and from dicts of numpy arrays) and the rig-log
// reader and writer.
#include <pamctl/dataset.hpp>
#include <pamctl/error.hpp>
#include <pamctl/provenance.hpp>
#include <pamctl/rig_log.hpp>
#include <pamctl/sample.hpp>
#include <pamctl/status.hpp>

#include <cmath>
#include <sstream>

#include "common.hpp"

namespace pamctl::python {
namespace {

std::string format_double(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

std::string sample_repr(const Sample& s) {
  return "Sample(time_s=" + format_double(s.time_s) +
         ", pressure_kpa=" + format_double(s.pressure_kpa) + ", fiber=" + format_double(s.fiber) +
         ", load_n=" + format_double(s.load_n) + ", length_mm=" + format_double(s.length_mm) +
         ", command_kpa=" + format_double(s.command_kpa) + ")";
}

py::array text_to_numpy(const std::vector<std::string>& values) {
  // numpy picks the fixed-width unicode dtype that fits; an empty column stays str-typed.
  py::module_ np = py::module_::import("numpy");
  return np.attr("array")(py::cast(values), py::arg("dtype") = "str");
}

bool is_text_array(const py::handle& obj) {
  if (py::isinstance<py::array>(obj)) {
    const char kind = py::reinterpret_borrow<py::array>(obj).dtype().kind();
    return kind == 'U' || kind == 'S' || kind == 'O';
  }
  if (py::isinstance<py::str>(obj)) return false;
  if (py::isinstance<py::sequence>(obj)) {
    const auto seq = py::reinterpret_borrow<py::sequence>(obj);
    return seq.size() > 0 && py::isinstance<py::str>(seq[0]);
  }
  return false;
}

// Sets column `name` from a numpy array or sequence: text when it holds strings, else numeric.
void set_column(Dataset& d, const std::string& name, const py::handle& values) {
  if (is_text_array(values)) {
    std::vector<std::string> text;
    for (auto v : py::reinterpret_borrow<py::iterable>(values)) text.push_back(py::str(v));
    d.set_text(name, std::move(text));
  } else {
    d.set_numeric(name, to_vector(values, ("column '" + name + "'").c_str()));
  }
}

py::object get_column(const Dataset& d, const std::string& name) {
  if (d.has_text(name)) return text_to_numpy(d.text(name));
  return to_numpy(std::vector<double>(d.numeric(name)));
}

Dataset dataset_from_dict(const py::dict& columns, const py::object& metadata) {
  Dataset d;
  for (auto item : columns) set_column(d, py::str(item.first), item.second);
  if (!metadata.is_none())
    for (auto item : py::reinterpret_borrow<py::dict>(metadata))
      d.metadata.emplace_back(py::str(item.first), py::str(item.second));
  return d;
}

RigLogReadOptions read_options(const py::object& required, const py::object& max_line_bytes) {
  RigLogReadOptions o;
  if (!required.is_none()) o.required = required.cast<std::vector<std::string>>();
  if (!max_line_bytes.is_none()) o.max_line_bytes = max_line_bytes.cast<std::size_t>();
  o.validate();
  return o;
}

}  // namespace

void bind_core(py::module_& m) {
  py::enum_<Status> status(m, "Status", "Outcome of one real-time call (pamctl/status.hpp).");
  status.value("OK", Status::kOk, "result valid")
      .value("WARMING_UP", Status::kWarmingUp, "valid, but the window is not yet full")
      .value("INVALID_INPUT", Status::kInvalidInput, "an input was NaN/infinite; output held")
      .value("HOLDING", Status::kHolding, "safety: the last valid command is held")
      .value("VENTED", Status::kVented, "safety: the command was set to 0 kPa")
      .value("SOLVER_FAILED", Status::kSolverFailed, "optimiser failed; fallback used")
      .value("DEADLINE_MISSED", Status::kDeadlineMissed, "deadline exceeded; fallback used")
      .value("SATURATED", Status::kSaturated, "valid but clamped to a limit")
      .value("NOT_CONFIGURED", Status::kNotConfigured, "used before being set up")
      .value("TRANSPORT_ERROR", Status::kTransportError, "message lost or peer gone")
      .value("OUT_OF_RANGE", Status::kOutOfRange,
             "a finite input outside the model's plausible range; output held")
      .value("SENSOR_FROZEN", Status::kSensorFrozen,
             "an input repeated the same value too long; output held")
      .def_property_readonly(
          "usable", [](Status s) { return is_usable(s); },
          "True for ok, warming_up and saturated: the accompanying value may be used.");
  // str() is the log name ("warming_up"), as in the rig and loop logs. Assigned, not def()'d:
  // def() would chain behind enum_'s own __str__, which accepts every argument.
  status.attr("__str__") = py::cpp_function([](Status s) { return std::string(to_string(s)); },
                                            py::name("__str__"), py::is_method(status));
  m.def(
      "status_from_string",
      [](const std::string& name) {
        for (int i = 0; i <= static_cast<int>(kLastStatus); ++i)
          if (name == to_string(static_cast<Status>(i))) return static_cast<Status>(i);
        throw ConfigError("status", "unknown status '" + name + "'");
      },
      py::arg("name"), "The Status whose log name (str(status), e.g. 'warming_up') is `name`.");

  m.attr("NOT_MEASURED") = kNotMeasured;

  def_fields(py::class_<Sample>(m, "Sample",
                                "One row of a rig log; fields the rig did not measure are NaN. "
                                "Units: time_s [s], pressure_kpa [kPa gauge], fiber [V], load_n "
                                "[N], length_mm [mm], command_kpa [kPa]."))
      .def(py::init([](double time_s, double pressure_kpa, double fiber, double load_n,
                       double length_mm, double command_kpa) {
             return Sample{time_s, pressure_kpa, fiber, load_n, length_mm, command_kpa};
           }),
           py::arg("time_s") = kNotMeasured, py::arg("pressure_kpa") = kNotMeasured,
           py::arg("fiber") = kNotMeasured, py::arg("load_n") = kNotMeasured,
           py::arg("length_mm") = kNotMeasured, py::arg("command_kpa") = kNotMeasured)
      .def("__repr__", &sample_repr);

  def_fields(py::class_<ProvenanceInput>(m, "ProvenanceInput",
                                         "One input file of the command that made an output."))
      .def(py::init<>());
  def_fields(py::class_<Provenance>(m, "Provenance",
                                    "Where an output file came from: pamctl version, command "
                                    "line, input files, time (every field optional)."))
      .def(py::init<>())
      .def("empty", &Provenance::empty, "True when no field is set (writers leave it out).");

  py::class_<RunRange>(m, "RunRange", "One run: the rows [begin, end) sharing a `run` id.")
      .def_readonly("begin", &RunRange::begin)
      .def_readonly("end", &RunRange::end)
      .def_readonly("run", &RunRange::run)
      .def_readonly("pattern", &RunRange::pattern)
      .def("__len__", &RunRange::size)
      .def("__repr__", [](const RunRange& r) {
        return "RunRange(begin=" + std::to_string(r.begin) + ", end=" + std::to_string(r.end) +
               ", run=" + std::to_string(r.run) + ", pattern='" + r.pattern + "')";
      });

  py::class_<Dataset>(m, "Dataset",
                      "A table of rig data: named numeric (float64, NaN = not measured) and "
                      "text columns in order, grouped in runs by the `run` column. Columns are "
                      "copied in and out as numpy arrays.")
      .def(py::init<>())
      .def(py::init(&dataset_from_dict), py::arg("columns"), py::arg("metadata") = py::none(),
           "From a dict {name: array}: arrays of numbers become numeric columns, arrays or "
           "lists of str become text columns. All must have the same length (DataError).")
      .def_property_readonly("rows", &Dataset::rows, "Number of rows.")
      .def("__len__", &Dataset::rows)
      .def_property_readonly("columns", &Dataset::column_names, "Column names in order.")
      .def("__contains__", [](const Dataset& d, const std::string& n) { return d.has(n); })
      .def("has_numeric", &Dataset::has_numeric, py::arg("name"))
      .def("has_text", &Dataset::has_text, py::arg("name"))
      .def("__getitem__", &get_column, py::arg("name"),
           "A copy of column `name`: float64 array, or str array for a text column. "
           "DataError if absent.")
      .def("__setitem__", &set_column, py::arg("name"), py::arg("values"),
           "Adds or replaces a column (size must equal rows unless the dataset is empty).")
      .def(
          "to_dict",
          [](const Dataset& d) {
            py::dict out;
            for (const auto& n : d.column_names()) out[py::str(n)] = get_column(d, n);
            return out;
          },
          "All columns as {name: numpy array}, in column order.")
      .def_static("from_dict", &dataset_from_dict, py::arg("columns"),
                  py::arg("metadata") = py::none())
      .def_property(
          "metadata",
          [](const Dataset& d) {
            py::dict out;
            for (const auto& [k, v] : d.metadata) out[py::str(k)] = v;
            return out;
          },
          [](Dataset& d, const py::dict& md) {
            d.metadata.clear();
            for (auto item : md) d.metadata.emplace_back(py::str(item.first), py::str(item.second));
          },
          "Metadata (`# key=value` lines of a rig log) as a dict; assign a dict to replace it "
          "(the returned dict is a copy).")
      .def("meta", &Dataset::meta, py::arg("key"), py::arg("fallback") = "",
           "The value of metadata `key`, or `fallback`.")
      .def("runs", &Dataset::runs, "The runs in row order (maximal blocks of equal `run`).")
      .def(
          "view",
          [](const Dataset& d, const std::string& name, const RunRange& run) {
            const ColumnView v = d.view(name, run);
            return to_numpy(std::vector<double>(v.begin(), v.end()));
          },
          py::arg("name"), py::arg("run"), "A copy of numeric column `name` within one run.")
      .def(
          "matrix",
          [](const Dataset& d, const std::vector<std::string>& names, const py::object& run) {
            const Eigen::MatrixXd mat =
                run.is_none() ? d.matrix(names) : d.matrix(names, run.cast<RunRange>());
            py::array_t<double> out({mat.rows(), mat.cols()});
            auto o = out.mutable_unchecked<2>();
            for (Eigen::Index i = 0; i < mat.rows(); ++i)
              for (Eigen::Index j = 0; j < mat.cols(); ++j) o(i, j) = mat(i, j);
            return out;
          },
          py::arg("names"), py::arg("run") = py::none(),
          "The listed numeric columns as a (rows, len(names)) float64 array, for all rows or "
          "one run.")
      .def("slice", &Dataset::slice, py::arg("begin"), py::arg("end"),
           "A new dataset with the rows [begin, end).")
      .def("sample", &Dataset::sample, py::arg("row"), "The standard fields of one row.")
      .def("append",
           py::overload_cast<const Sample&, std::int64_t, const std::string&>(&Dataset::append),
           py::arg("sample"), py::arg("run") = 0, py::arg("pattern") = "",
           "Appends one row (creates the standard columns on the first call).")
      .def("extend", py::overload_cast<const Dataset&>(&Dataset::append), py::arg("other"),
           "Appends all rows of `other` (same columns, same kinds).")
      .def(
          "write", [](const Dataset& d, const std::string& path) { write_rig_log(path, d); },
          py::arg("path"),
          "Writes the dataset as a rig log through write_output() (atomically for a file; "
          "IoError).")
      .def_static(
          "read",
          [](const std::string& path, const py::object& required, const py::object& max_line) {
            return read_rig_log(path, read_options(required, max_line));
          },
          py::arg("path"), py::arg("required") = py::none(), py::arg("max_line_bytes") = py::none(),
          "Reads a rig log; `required` lists columns that must be present and finite "
          "(default: pressure_kpa, fiber). DataError names file, line and column.")
      .def("__repr__", [](const Dataset& d) {
        std::string cols;
        for (const auto& n : d.column_names()) cols += (cols.empty() ? "" : ", ") + n;
        return "Dataset(rows=" + std::to_string(d.rows()) +
               ", runs=" + std::to_string(d.runs().size()) + ", columns=[" + cols + "])";
      });

  m.def(
      "read_rig_log",
      [](const std::string& path, const py::object& required, const py::object& max_line) {
        return read_rig_log(path, read_options(required, max_line));
      },
      py::arg("path"), py::arg("required") = py::none(), py::arg("max_line_bytes") = py::none(),
      "Reads a rig log (docs/rig-log.md). `required`: columns that must be present and finite "
      "besides time_s (default ['pressure_kpa', 'fiber']). Raises DataError naming file, line "
      "and column.");
  m.def(
      "parse_rig_log",
      [](const std::string& text, const std::string& name, const py::object& required,
         const py::object& max_line) {
        return parse_rig_log(text, name, read_options(required, max_line));
      },
      py::arg("text"), py::arg("name") = "<string>", py::arg("required") = py::none(),
      py::arg("max_line_bytes") = py::none(),
      "Parses rig-log text held in memory; `name` stands for the path in error messages.");
  m.def("format_rig_log", &format_rig_log, py::arg("data"), py::arg("name") = "",
        "The dataset as rig-log text (what write_rig_log writes); DataError for data the "
        "format cannot hold.");
  m.def("write_rig_log", &write_rig_log, py::arg("path"), py::arg("data"),
        "Writes a dataset as a rig log through write_output(): on failure (IoError) nothing is "
        "changed.");
  m.def("write_output", &write_output, py::arg("path"), py::arg("contents"),
        "Writes `contents` to `path` by pamctl's data-safety rules (docs/errors.md): a file is "
        "replaced atomically (temporary file + rename), a symlink is followed and its target "
        "replaced, a device, FIFO or socket is written in place, '-' is standard output; a "
        "folder, block device, dangling symlink or hard-linked file is refused (IoError).");
  m.def(
      "check_outputs",
      [](const std::vector<std::pair<std::string, std::string>>& outputs,
         const std::vector<std::pair<std::string, std::string>>& inputs) {
        const auto named = [](const std::vector<std::pair<std::string, std::string>>& v) {
          std::vector<NamedPath> out;
          for (const auto& [option, path] : v) out.push_back({option, path});
          return out;
        };
        check_outputs(named(outputs), named(inputs));
      },
      py::arg("outputs"), py::arg("inputs"),
      "Checks a program's outputs before it does any work, as every pamctl command does: "
      "`outputs` and `inputs` are lists of (option, path); IoError when an output cannot be "
      "written safely, is one of the inputs (same file by path, symlink or hard link) or "
      "repeats another output. Empty input paths are skipped (options not given).");
  m.def("write_file_atomically", &write_file_atomically, py::arg("path"), py::arg("contents"),
        "The former name of write_output() (same behaviour).");
}

}  // namespace pamctl::python
