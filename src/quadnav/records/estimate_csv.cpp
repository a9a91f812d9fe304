#include "quadnav/records/estimate_csv.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "quadnav/math/time.hpp"

namespace quadnav::records {

std::vector<std::string> EstimateSchema::columns() const {
  std::vector<std::string> c{"t_s"};
  for (const auto& s : states) c.push_back(s);
  for (const auto& s : states) c.push_back("sigma_" + s);
  for (const auto& k : kinds) c.push_back("nis_" + k.name);
  for (const char* prefix : {"innov_", "innov_var_"}) {
    for (const auto& k : kinds) {
      if (k.components.empty()) {
        c.push_back(prefix + k.name);
      } else {
        for (const auto& comp : k.components) c.push_back(prefix + k.name + "_" + comp);
      }
    }
  }
  for (const auto& g : validity) c.push_back(g + "_valid");
  for (const auto& k : kinds) c.push_back("status_" + k.name);
  return c;
}

std::vector<std::string> ErrorSchema::columns() const {
  std::vector<std::string> c{"t_s"};
  for (const auto& s : states) c.push_back("e_" + s);
  for (const char* a : {"attitude_total_rad", "attitude_heading_rad", "attitude_inclination_rad", "nees_attitude",
                        "nees_position", "nees", "nees_dof"}) {
    c.push_back(a);
  }
  return c;
}

std::size_t EstimateSchema::innovation_count() const {
  std::size_t n = 0;
  for (const auto& k : kinds) n += static_cast<std::size_t>(k.dim());
  return n;
}

std::size_t EstimateSchema::component_offset(std::size_t kind) const {
  std::size_t n = 0;
  for (std::size_t i = 0; i < kind; ++i) n += static_cast<std::size_t>(kinds[i].dim());
  return n;
}

EstimateRow::EstimateRow(const EstimateSchema& schema)
    : schema_(&schema), cells_(schema.width(), std::numeric_limits<double>::quiet_NaN()) {}

void EstimateRow::start(std::uint64_t time_us) {
  std::fill(cells_.begin(), cells_.end(), std::numeric_limits<double>::quiet_NaN());
  cells_[0] = math::to_seconds(time_us);
}

void EstimateRow::set_state(const Eigen::VectorXd& x, const Eigen::MatrixXd& P) {
  const std::size_t n = schema_->states.size();
  if (static_cast<std::size_t>(x.size()) != n || static_cast<std::size_t>(P.rows()) != n) {
    throw std::logic_error("EstimateRow::set_state: state size does not match the schema");
  }
  for (std::size_t i = 0; i < n; ++i) {
    const auto k = static_cast<Eigen::Index>(i);
    cells_[1 + i] = x(k);
    cells_[schema_->sigma_offset() + i] = std::sqrt(std::max(0.0, P(k, k)));
  }
}

void EstimateRow::set_nis(std::size_t kind, double nis) { cells_[schema_->nis_offset() + kind] = nis; }

void EstimateRow::set_valid(std::size_t group, bool valid) {
  cells_[schema_->validity_offset() + group] = valid ? 1.0 : 0.0;
}

void EstimateRow::set_status(std::size_t kind, MeasurementStatus status) {
  cells_[schema_->status_offset() + kind] = static_cast<double>(static_cast<int>(status));
}

void EstimateRow::set_measurement(std::size_t kind, double nis, const Eigen::VectorXd& y, const Eigen::VectorXd& s_diag) {
  set_nis(kind, nis);
  const auto dim = static_cast<Eigen::Index>(schema_->kinds[kind].dim());
  if (y.size() != dim || s_diag.size() != dim) {
    throw std::logic_error("EstimateRow::set_measurement: innovation size does not match the schema");
  }
  const std::size_t c = schema_->component_offset(kind);
  for (Eigen::Index i = 0; i < dim; ++i) {
    cells_[schema_->innovation_offset() + c + static_cast<std::size_t>(i)] = y(i);
    cells_[schema_->innovation_variance_offset() + c + static_cast<std::size_t>(i)] = s_diag(i);
  }
}

EstimateCsvWriter::EstimateCsvWriter(const std::string& path, const EstimateSchema& schema)
    : csv_(path, schema.columns()) {}

void EstimateCsvWriter::write(const EstimateRow& row) { write(row.cells()); }
void EstimateCsvWriter::write(const std::vector<double>& cells) { csv_.row(cells.data(), cells.size()); }

}  // namespace quadnav::records
