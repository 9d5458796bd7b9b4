#include "table_sub_controller.hpp"

#include <algorithm>
#include <cmath>
#include <compctl/core/error.hpp>
#include <compctl/core/fields.hpp>
#include <compctl/core/json.hpp>
#include <compctl/core/names.hpp>

namespace compctl {
namespace {

double transform(TableTransform t, double x) {
  switch (t) {
    case TableTransform::identity:
      return x;
    case TableTransform::logistic:
      return 1.0 / (1.0 + std::exp(-x));
    case TableTransform::tanh:
      return std::tanh(x);
    case TableTransform::clip:
      return std::clamp(x, -1.0, 1.0);
  }
  return x;
}

}  // namespace

// A segment's fields: one list gives its JSON reader, writer and range checks.
template <typename V>
void visit(TableSegment& s, V&& v) {
  static const EnumNames<TableTransform> transforms{{"identity", TableTransform::identity},
                                                    {"logistic", TableTransform::logistic},
                                                    {"tanh", TableTransform::tanh},
                                                    {"clip", TableTransform::clip}};
  v("count", s.count, between(1, 65536));
  v("transform", s.transform, transforms);
  v("scale", s.scale, finite());
  v("offset", s.offset, finite());
}

// The table's own settings besides its segments.
struct TableSettings {
  int inputs = 0;
};

template <typename V>
void visit(TableSettings& s, V&& v) {
  v("inputs", s.inputs, between(0, 4096));
}

TableDecode TableDecode::identity(int n) { return TableDecode{{TableSegment{n, TableTransform::identity, 1.0, 0.0}}}; }

Eigen::Index TableDecode::size() const {
  Eigen::Index n = 0;
  for (const auto& s : segments) n += s.count;
  return n;
}

void TableDecode::apply(const double* genes, double* values) const {
  Eigen::Index i = 0;
  for (const auto& s : segments)
    for (int c = 0; c < s.count; ++c, ++i) values[i] = s.offset + s.scale * transform(s.transform, genes[i]);
}

void TableDecode::validate(const std::string& owner) const {
  if (segments.empty()) throw ConfigError(owner + ".segments", "[]", "a table needs at least one segment");
  Eigen::Index total = 0;
  for (std::size_t i = 0; i < segments.size(); ++i) {
    check_fields(segments[i], indexed(owner + ".segments", i));
    total += segments[i].count;
  }
  if (total > 65536) throw ConfigError(owner + ".segments", std::to_string(total) + " entries", "at most 65536 in all");
}

nlohmann::json TableDecode::to_json() const {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& s : segments) a.push_back(fields_to_json(s));
  return a;
}

TableDecode TableDecode::from_json(const nlohmann::json& j, const std::string& owner) {
  if (!j.is_array()) throw ConfigError(owner + ".segments", j.dump(), "must be an array of segments");
  TableDecode d;
  for (std::size_t i = 0; i < j.size(); ++i) {
    const std::string field = indexed(owner + ".segments", i);
    const nlohmann::json& e = j[i];
    if (!e.is_object()) throw ConfigError(field, e.dump(), "a segment must be a JSON object");
    TableSegment s;
    read_fields(e, field, s);
    d.segments.push_back(s);
  }
  d.validate(owner);
  return d;
}

TableSubController::TableSubController(TableDecode decode, int inputs) : decode_(std::move(decode)), inputs_(inputs) {
  decode_.validate();
  check_fields(TableSettings{inputs}, "table");
  reset_parameters(decode_.size());
}

nlohmann::json TableSubController::settings() const { return {{"inputs", inputs_}, {"segments", decode_.to_json()}}; }

void TableSubController::step(const Eigen::Ref<const Eigen::VectorXd>& parameters, Eigen::Ref<Eigen::VectorXd>,
                              const Eigen::Ref<const Eigen::VectorXd>&, Eigen::Ref<Eigen::VectorXd> output) const {
  decode_.apply(parameters.data(), output.data());
}

void TableSubController::respond(const Eigen::Ref<const Eigen::VectorXd>& parameters,
                                 const Eigen::Ref<const Eigen::MatrixXd>& inputs, Eigen::Ref<Eigen::MatrixXd> outputs,
                                 Eigen::Ref<Eigen::VectorXd>) const {
  if (inputs.cols() == 0) return;
  decode_.apply(parameters.data(), outputs.col(0).data());
  for (Eigen::Index t = 1; t < inputs.cols(); ++t) outputs.col(t) = outputs.col(0);
}

Eigen::VectorXd TableSubController::table() const {
  Eigen::VectorXd values(decode_.size());
  decode_.apply(parameters().data(), values.data());
  return values;
}

TableSubController TableSubController::from_settings(const nlohmann::json& settings) {
  if (!settings.is_object()) throw ConfigError("table", settings.dump(), "table settings must be a JSON object");
  TableSettings s;
  read_fields(settings, "table", s, {"segments"});
  if (!settings.contains("segments")) throw ConfigError("table.segments", "missing", "a table needs its segments");
  return TableSubController(TableDecode::from_json(settings["segments"]), s.inputs);
}

}  // namespace compctl
