#pragma once
/// @file
/// Accuracy of an estimator on a dataset: RMSE (paper Eq. 3) per target, per pattern (or per
/// run), per load and overall.

#include <cstddef>
#include <string>
#include <vector>

#include <pamctl/dataset.hpp>
#include <pamctl/estimators/estimator.hpp>

namespace pamctl {

/// RMSE over one group of rows.
struct GroupRmse {
  std::string group;     ///< pattern name, run id, or load label such as "1.2"
  double rmse = 0.0;     ///< in the target's unit
  std::size_t rows = 0;  ///< rows scored
};

/// The scores of one target.
struct TargetEvaluation {
  std::string name;                 ///< e.g. "length_mm"
  std::string unit;                 ///< e.g. "mm"
  double rmse = 0.0;                ///< over all scored rows (Eq. 3)
  std::size_t rows = 0;             ///< rows scored
  std::string group_column;         ///< "pattern" if the data has it, else "run"
  std::vector<GroupRmse> by_group;  ///< step, triangle, random first, then others in order
  std::vector<GroupRmse> by_load;   ///< by each run's mean load_n rounded to 0.1 N (if known)
};

/// The scores of one estimator on one dataset.
struct Evaluation {
  std::string kind;                       ///< estimator kind
  std::size_t excluded_per_run = 0;       ///< lookback - 1 leading rows of each run, unscored
  std::size_t runs = 0;                   ///< runs in the data
  std::vector<TargetEvaluation> targets;  ///< in the estimator's target order
};

/// Scores `estimator` on `data` with predict_targets(). Rows are scored where the estimate and
/// the ground truth are finite, excluding the first lookback()-1 rows of each run. Throws
/// DataError if `data` lacks a target or input column.
Evaluation evaluate(const Estimator& estimator, const Dataset& data);

/// Root mean square of (estimate - truth) over the pairs where both are finite (Eq. 3);
/// NaN when there are none.
double rmse(const std::vector<double>& estimate, const std::vector<double>& truth);

}  // namespace pamctl
