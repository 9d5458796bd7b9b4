#pragma once
/// TableSubController: a sub-controller whose output is a constant table decoded from its genes (the snake's CPG
/// amplitudes and offsets), one gene per entry. The decode segments: docs/compositional.md.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sub_controller.hpp"

namespace compctl {

/// What a segment applies to each gene; JSON names "identity", "logistic", "tanh", "clip".
enum class TableTransform { identity, logistic, tanh, clip };

struct TableSegment {
  int count = 1;
  TableTransform transform = TableTransform::identity;
  double scale = 1.0;
  double offset = 0.0;
};

/// How genes become table entries: segments, each value = offset + scale * f(gene) (docs/compositional.md).
struct TableDecode {
  std::vector<TableSegment> segments;

  /// A table of n entries equal to their genes.
  static TableDecode identity(int n);
  /// Total entries (the sum of the counts).
  Eigen::Index size() const;
  /// values[i] for every entry i from genes[i]; both arrays of size() doubles.
  void apply(const double* genes, double* values) const;
  /// Throws ConfigError ("<owner>.segments[i].count" etc.): at least one segment, counts >= 1 (total <= 65536),
  /// scale and offset finite.
  void validate(const std::string& owner = "table") const;
  /// [{"count": 8, "transform": "logistic", "scale": 0.785, "offset": 0}, ...]
  nlohmann::json to_json() const;
  /// Throws ConfigError naming the field.
  static TableDecode from_json(const nlohmann::json& j, const std::string& owner = "table");
};

class TableSubController final : public SubController {
 public:
  /// Zero genes. inputs: how many input signals it accepts (and ignores), so that it can sit in a
  /// controller whose inputs are given. Throws ConfigError for an invalid decode or inputs < 0.
  explicit TableSubController(TableDecode decode, int inputs = 0);

  std::string kind() const override { return "table"; }
  /// {"inputs": I, "segments": [...]}
  nlohmann::json settings() const override;
  Eigen::Index input_size() const override { return inputs_; }
  Eigen::Index output_size() const override { return decode_.size(); }
  Eigen::Index parameter_count() const override { return decode_.size(); }
  Eigen::Index state_size() const override { return 0; }
  void step(const Eigen::Ref<const Eigen::VectorXd>& parameters, Eigen::Ref<Eigen::VectorXd> state,
            const Eigen::Ref<const Eigen::VectorXd>& input, Eigen::Ref<Eigen::VectorXd> output) const override;
  void respond(const Eigen::Ref<const Eigen::VectorXd>& parameters, const Eigen::Ref<const Eigen::MatrixXd>& inputs,
               Eigen::Ref<Eigen::MatrixXd> outputs, Eigen::Ref<Eigen::VectorXd> state) const override;
  std::unique_ptr<SubController> clone() const override { return std::make_unique<TableSubController>(*this); }

  const TableDecode& decode() const { return decode_; }
  /// The decoded table of the held parameters.
  Eigen::VectorXd table() const;

  /// Builds from settings() JSON. Throws ConfigError naming the field.
  static TableSubController from_settings(const nlohmann::json& settings);

 private:
  TableDecode decode_;
  int inputs_;
};

}  // namespace compctl
