// Uses the installed package: core types, the rig-log round trip and an estimator. Built with
// the compiler's default -march (not the library's -march=native): Eigen objects that cross the
// boundary must agree on their heap alignment (EIGEN_MAX_ALIGN_BYTES, published by pamctl::core).
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include <pamctl/dataset.hpp>
#include <pamctl/estimators/estimator.hpp>
#include <pamctl/rig_log.hpp>

int main() {
  pamctl::Dataset d;
  for (int i = 0; i < 10; ++i) {
    pamctl::Sample s;
    s.time_s = 0.1 * i;
    s.pressure_kpa = 10.0 * i;
    s.fiber = 1.0 - 0.01 * i;
    s.length_mm = 100.0 - 0.5 * i;
    d.append(s, 0, "step");
  }
  pamctl::write_rig_log("consumer.csv", d);
  const pamctl::Dataset back = pamctl::read_rig_log("consumer.csv");
  // Allocated by the library, freed here (a mismatch of alignment aborts in free()).
  double column_sum = 0.0;
  for (int k = 0; k < 3; ++k) {
    const Eigen::MatrixXd m = back.matrix({"pressure_kpa", "length_mm"});
    column_sum = m.col(0).sum();
  }
  pamctl::TruthEstimator truth;
  const pamctl::Estimate e = truth.update(back.sample(9));
  if (back.rows() != 10 || std::abs(column_sum - 450.0) > 1e-9 || e.status != pamctl::Status::kOk ||
      std::abs(e.length_mm - 95.5) > 1e-12) {
    std::fprintf(stderr, "consumer: unexpected result\n");
    return EXIT_FAILURE;
  }
  std::puts("consumer: ok");
  return EXIT_SUCCESS;
}
