#include "table_sub_controller.hpp"

#include <algorithm>
#include <cmath>
#include <compctl/core/error.hpp>
#include <compctl/core/json.hpp>
#include <compctl/core/parameters.hpp>

namespace compctl {
namespace {

std::string indexed(const std::string& owner, const char* name, std::size_t i) {
  std::string s = owner;
  s += '.';
  s += name;
  s += '[';
  s += std::to_string(i);
  s += ']';
  return s;
}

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

std::string table_transform_name(TableTransform t) {
  switch (t) {
    case TableTransform::identity:
      return "identity";
    case TableTransform::logistic:
      return "logistic";
    case TableTransform::tanh:
      return "tanh";
    case TableTransform::clip:
      return "clip";
  }
  return "identity";
}

TableTransform table_transform_from_name(const std::string& name, const std::string& field) {
  for (TableTransform t :
       {TableTransform::identity, TableTransform::logistic, TableTransform::tanh, TableTransform::clip})
    if (table_transform_name(t) == name) return t;
  throw ConfigError(field, "'" + name + "'", "unknown transform; choose identity, logistic, tanh or clip");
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
    const TableSegment& s = segments[i];
    if (s.count < 1 || s.count > 65536)
      throw ConfigError(indexed(owner, "segments", i) + ".count", std::to_string(s.count),
                        "must be between 1 and 65536");
    if (!std::isfinite(s.scale))
      throw ConfigError(indexed(owner, "segments", i) + ".scale", std::to_string(s.scale), "must be finite");
    if (!std::isfinite(s.offset))
      throw ConfigError(indexed(owner, "segments", i) + ".offset", std::to_string(s.offset), "must be finite");
    total += s.count;
  }
  if (total > 65536) throw ConfigError(owner + ".segments", std::to_string(total) + " entries", "at most 65536 in all");
}

nlohmann::json TableDecode::to_json() const {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& s : segments)
    a.push_back({{"count", s.count},
                 {"transform", table_transform_name(s.transform)},
                 {"scale", double_to_json(s.scale)},
                 {"offset", double_to_json(s.offset)}});
  return a;
}

TableDecode TableDecode::from_json(const nlohmann::json& j, const std::string& owner) {
  if (!j.is_array()) throw ConfigError(owner + ".segments", j.dump(), "must be an array of segments");
  TableDecode d;
  for (std::size_t i = 0; i < j.size(); ++i) {
    const std::string field = indexed(owner, "segments", i);
    const nlohmann::json& e = j[i];
    if (!e.is_object()) throw ConfigError(field, e.dump(), "a segment must be a JSON object");
    reject_unknown_fields(field, e, {"count", "transform", "scale", "offset"});
    TableSegment s;
    read_field(field, e, "count", s.count);
    std::string name = "identity";
    read_field(field, e, "transform", name);
    s.transform = table_transform_from_name(name, field + ".transform");
    auto number = [&](const char* key, double& target) {
      const auto it = e.find(key);
      if (it == e.end()) return;
      if (!it->is_number()) throw ConfigError(field + "." + key, it->dump(), "must be a number");
      target = it->get<double>();
    };
    number("scale", s.scale);
    number("offset", s.offset);
    d.segments.push_back(s);
  }
  d.validate(owner);
  return d;
}

TableSubController::TableSubController(TableDecode decode, int inputs) : decode_(std::move(decode)), inputs_(inputs) {
  decode_.validate();
  require(inputs >= 0 && inputs <= 4096, "table", "inputs", inputs, "must be between 0 and 4096");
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
  reject_unknown_fields("table", settings, {"inputs", "segments"});
  int inputs = 0;
  read_field("table", settings, "inputs", inputs);
  if (!settings.contains("segments")) throw ConfigError("table.segments", "missing", "a table needs its segments");
  return TableSubController(TableDecode::from_json(settings["segments"]), inputs);
}

}  // namespace compctl
