#pragma once
// Helpers shared by the trainers: filtered inputs and fitted normalisation. Private.

#include <Eigen/Core>
#include <string>
#include <vector>

#include <pamctl/dataset.hpp>
#include <pamctl/estimators/model_estimator.hpp>

namespace pamctl::detail {

/// The causal moving average of the named columns, per run, exactly as InputPipeline applies
/// it but in physical units (double). Rows with a non-finite input are NaN and, as in
/// streaming, do not enter the filter. Throws DataError for a missing column.
Eigen::MatrixXd filtered_inputs(const Dataset& data, const std::vector<std::string>& names,
                                std::size_t filter_window);

/// The named columns as a rows x n matrix (NaN kept). Throws DataError for a missing column.
Eigen::MatrixXd columns(const Dataset& data, const std::vector<std::string>& names);

/// Mean and standard deviation (population) of each column over its finite entries; a
/// standard deviation below 1e-9 of the scale (constant column) becomes 1.
void fit_normalisation(const Eigen::MatrixXd& m, std::vector<double>& mean,
                       std::vector<double>& std);

/// The plausible range of each named raw column over its finite entries: [min - m, max + m]
/// with m = margin x (max - min), or margin x max(1, |value|) for a constant column (a span of
/// 0 would refuse any other value). Sets p.input_min, p.input_max and p.range_margin; a column
/// without finite values leaves no range at all. Throws DataError for a missing column.
void fit_input_range(const Dataset& data, const std::vector<std::string>& names, double margin,
                     Preprocessing& p);

/// A ModelInfo with names, units, filter window and lookback set (normalisation empty).
ModelInfo make_info(const std::string& kind, const std::vector<std::string>& inputs,
                    const std::vector<std::string>& targets, std::size_t filter_window,
                    std::size_t lookback);

}  // namespace pamctl::detail
