#include "targets.hpp"

#include <sys/mman.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <optional>

#include <pamctl/board/protocol.hpp>
#include <pamctl/controllers/plant_model.hpp>
#include <pamctl/error.hpp>
#include <pamctl/estimators/training.hpp>
#include <pamctl/rig_log.hpp>

namespace pamctl::fuzz {
namespace {

[[noreturn]] void finding(const std::string& what) { throw FuzzFinding(what); }

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void expect_equal(const Dataset& a, const Dataset& b, const std::string& what) {
  if (a.column_names() != b.column_names() || a.rows() != b.rows() || a.metadata != b.metadata)
    finding(what + ": different columns, rows or metadata");
  for (const auto& n : a.column_names()) {
    if (a.has_text(n) != b.has_text(n)) finding(what + ": column '" + n + "' changed kind");
    if (a.has_text(n)) {
      if (a.text(n) != b.text(n)) finding(what + ": text of column '" + n + "' changed");
      continue;
    }
    const auto& x = a.numeric(n);
    const auto& y = b.numeric(n);
    for (std::size_t i = 0; i < x.size(); ++i)
      if (!(std::isnan(x[i]) && std::isnan(y[i])) && !same_bits(x[i], y[i]))
        finding(what + ": value " + std::to_string(i) + " of column '" + n + "' changed");
  }
}

/// What parsing gave: a dataset, or the error's line, column and message without the file.
struct Outcome {
  std::optional<Dataset> data;
  std::size_t line = 0;
  std::string column, message;
};

template <class Parse>
Outcome outcome_of(Parse parse) {
  Outcome o;
  try {
    o.data = parse();
  } catch (const DataError& e) {
    const std::string what = e.what();
    if (what.rfind(e.file(), 0) != 0) finding("a DataError message does not start with the file");
    if (what.find('\n') != std::string::npos) finding("a DataError message has a line break");
    o.line = e.line();
    o.column = e.column();
    o.message = what.substr(e.file().size());
  }
  return o;
}

void rig_log(const std::string& bytes) {
  // The default requirements: only DataError may come out.
  (void)outcome_of([&] { return parse_rig_log(bytes, "fuzz.csv"); });

  // A small line limit, so that a file is read in blocks of a few dozen bytes: reading a file
  // and parsing the same bytes in memory must agree, on the data or on the error.
  RigLogReadOptions small = RigLogReadOptions::requiring({});
  small.max_line_bytes = 64;
  const Outcome mem = outcome_of([&] { return parse_rig_log(bytes, "fuzz.csv", small); });
  Outcome file;
  with_file(bytes, [&](const std::string& path) {
    file = outcome_of([&] { return read_rig_log(path, small); });
  });
  if (mem.data.has_value() != file.data.has_value())
    finding("read_rig_log and parse_rig_log disagree on accepting the input: " + mem.message +
            file.message);
  if (mem.data) {
    expect_equal(*mem.data, *file.data, "read_rig_log vs parse_rig_log");
  } else if (mem.line != file.line || mem.column != file.column || mem.message != file.message) {
    finding("read_rig_log and parse_rig_log give different errors: '" + mem.message + "' vs '" +
            file.message + "'");
  }

  // Whatever parses (only time_s required) formats, and reads back to the same data.
  Dataset d;
  try {
    d = parse_rig_log(bytes, "fuzz.csv", RigLogReadOptions::requiring({}));
  } catch (const DataError&) {
    return;
  }
  for (const auto& run : d.runs()) {
    const auto& t = d.numeric("time_s");
    for (std::size_t i = run.begin; i < run.end; ++i)
      if (!std::isfinite(t[i]) || (i > run.begin && !(t[i] > t[i - 1])))
        finding("accepted a time_s that is not finite and increasing within a run");
  }
  std::string once;
  try {
    once = format_rig_log(d, "fuzz.csv");
  } catch (const DataError& e) {
    finding(std::string("format_rig_log refused data the reader accepted: ") + e.what());
  }
  Dataset back;
  try {
    back = parse_rig_log(once, "again.csv", RigLogReadOptions::requiring({}));
  } catch (const DataError& e) {
    finding(std::string("the reader refused what format_rig_log wrote: ") + e.what());
  }
  expect_equal(d, back, "parse -> format -> parse");
  if (format_rig_log(back, "again.csv") != once) finding("formatting is not stable");
}

void model_file(const std::string& bytes) {
  std::unique_ptr<Estimator> e;
  try {
    e = parse_estimator(bytes, "fuzz.json");
  } catch (const ModelError& err) {
    if (std::string(err.what()).rfind("fuzz.json", 0) != 0)
      finding("a ModelError message does not start with the file");
    return;
  }
  if (!e) finding("parse_estimator returned no estimator and no error");
  // A model that loaded must run: ticks on plausible and on missing inputs (real-time path,
  // noexcept, no crash under the sanitizers).
  Sample s;
  s.time_s = 0.0;
  s.pressure_kpa = 150.0;
  s.fiber = 0.9;
  s.load_n = 1.5;
  for (std::size_t i = 0; i < e->lookback() + 1 && i < 64; ++i) (void)e->update(s);
  (void)e->update(Sample{});
  e->reset();
}

void plant_file(const std::string& bytes) {
  PlantModel m;
  try {
    m = parse_plant_model(bytes, "fuzz.json");
  } catch (const ModelError& err) {
    if (std::string(err.what()).rfind("fuzz.json", 0) != 0)
      finding("a ModelError message does not start with the file");
    return;
  }
  // What loads is valid, writes, and loads back to the same text (under the same file name:
  // parse_plant_model records the name it was given in fit.source).
  try {
    m.validate();
  } catch (const Error& err) {
    finding(std::string("parse_plant_model accepted a model validate() refuses: ") + err.what());
  }
  const std::string once = to_json(m);
  try {
    if (to_json(parse_plant_model(once, "fuzz.json")) != once)
      finding("plant file: to_json -> parse -> to_json is not stable");
  } catch (const ModelError& err) {
    finding(std::string("parse_plant_model refused what to_json wrote: ") + err.what());
  }
  (void)m.static_length_mm(150.0, 1.5);
  (void)m.inverse_static_kpa(90.0, 1.5);
}

// The sensor-board wire protocol (docs/board-protocol.md): bytes from a serial line, fed in
// the chunks the first byte picks (both protocol versions: the seeds hold version 1 and 2
// frames). Every frame the decoder accepts must be a frame the encoders write, in its version,
// byte for byte, found as such in the input between two delimiters: no corrupted frame
// is ever acted on; and every byte is accounted for.
void board_frames(const std::string& bytes) {
  if (bytes.empty()) return;
  const std::size_t chunk = 1 + static_cast<unsigned char>(bytes[0]) % 64;
  const auto* data = reinterpret_cast<const std::uint8_t*>(bytes.data()) + 1;
  const std::size_t n = bytes.size() - 1;
  const std::string input(reinterpret_cast<const char*>(data), n);
  board::FrameDecoder d;
  board::Frame out[64];
  std::size_t accepted = 0;
  for (std::size_t at = 0; at < n; at += chunk) {
    const std::size_t k = d.feed(data + at, std::min(chunk, n - at), out, 64);
    for (std::size_t i = 0; i < k; ++i) {
      const board::Frame& f = out[i];
      std::uint8_t again[board::kMaxFrameBytes];
      std::size_t len = 0;
      switch (f.kind) {
        case board::Frame::Kind::kSample:
          len = board::encode_sample(f.seq, f.sample, again, f.version);
          break;
        case board::Frame::Kind::kHello:
          len = board::encode_hello(f.seq, f.hello, again, f.version);
          break;
        case board::Frame::Kind::kConfig:
          len = board::encode_config(f.seq, f.config, again, f.version);
          break;
        case board::Frame::Kind::kSetpoint:
          len = board::encode_setpoint(f.seq, f.setpoint_counts, again, f.version);
          break;
      }
      if (len == 0) finding("board: an accepted frame does not encode");
      // The frame as it was on the line: after a delimiter (or at the start) up to its own.
      const std::string body(reinterpret_cast<const char*>(again), len);
      bool whole = false;
      for (std::size_t pos = input.find(body); pos != std::string::npos && !whole;
           pos = input.find(body, pos + 1))
        whole = pos == 0 || input[pos - 1] == '\0';
      if (!whole) finding("board: an accepted frame is not a whole frame of the input");
    }
    accepted += k;
  }
  const board::LinkStats& st = d.stats();
  if (st.bytes != n) finding("board: bytes fed are not all counted");
  if (st.frames != accepted + d.overflow()) finding("board: accepted frames miscounted");
}

}  // namespace

const std::vector<FuzzTarget>& targets() {
  // To fuzz another loader, add one line here (and its #include above), e.g.
  //   {"model_file", [](const std::string& b) { with_file(b, [](const std::string& p) {
  //        try { (void)load_estimator(p); } catch (const ModelError&) {} }); }},
  // link its library to pamctl_fuzz_targets (tests/fuzz/CMakeLists.txt) and put a few valid
  // files in tests/fuzz/corpus/<name>/.
  static const std::vector<FuzzTarget> all = {
      {"rig_log", rig_log},
      {"model_file", model_file},
      {"plant_file", plant_file},
      {"board_frames", board_frames},
  };
  return all;
}

void with_file(const std::string& bytes, const std::function<void(const std::string&)>& load) {
  const int fd = ::memfd_create("pamctl-fuzz", MFD_CLOEXEC);
  if (fd < 0) throw std::runtime_error("memfd_create failed");
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  for (std::size_t done = 0; done < bytes.size();) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n <= 0) throw std::runtime_error("writing the in-memory file failed");
    done += static_cast<std::size_t>(n);
  }
  load("/proc/self/fd/" + std::to_string(fd));
}

}  // namespace pamctl::fuzz
