// Typed reading of the JSON files clothloop writes and reads back (episode logs, compare's
// physical checks): every missing or mistyped field is an InputError naming where it is.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <type_traits>

#include "clothloop/core/errors.h"
#include "clothloop/core/scene.h"

namespace clothloop::app {

/// Reads fields of one JSON object, naming `where` and the field in every error.
class Fields {
 public:
  Fields(const nlohmann::json& object, std::string where) : object_(object), where_(std::move(where)) {
    if (!object_.is_object()) throw InputError(where_ + ": must be a JSON object");
  }

  const nlohmann::json& at(const char* key) const {
    const auto it = object_.find(key);
    if (it == object_.end()) throw InputError(where_ + ": missing field '" + key + "'");
    return *it;
  }
  bool has(const char* key) const { return object_.contains(key) && !object_[key].is_null(); }
  std::string where(const char* key) const { return where_ + ": '" + key + "'"; }

  template <typename T>
  T get(const char* key) const {
    const nlohmann::json& value = at(key);
    if constexpr (std::is_same_v<T, bool>) {
      if (!value.is_boolean()) throw InputError(where(key) + " must be true or false");
    } else if constexpr (std::is_arithmetic_v<T>) {
      if (!value.is_number()) throw InputError(where(key) + " must be a number");
      if constexpr (std::is_integral_v<T>)
        if (!value.is_number_integer()) throw InputError(where(key) + " must be a whole number");
    } else {
      if (!value.is_string()) throw InputError(where(key) + " must be a string");
    }
    return value.get<T>();
  }
  template <typename T>
  std::optional<T> optional(const char* key) const {
    return has(key) ? std::optional<T>(get<T>(key)) : std::nullopt;
  }
  Eigen::Vector2d vector2(const char* key) const {
    const nlohmann::json& value = at(key);
    if (!value.is_array() || value.size() != 2 || !value[0].is_number() || !value[1].is_number())
      throw InputError(where(key) + " must be two numbers");
    return {value[0].get<double>(), value[1].get<double>()};
  }
  template <typename Choice>
  Choice choice(const char* key) const {
    return parse_choice<Choice>(get<std::string>(key), where(key));
  }

 private:
  const nlohmann::json& object_;
  std::string where_;
};

}  // namespace clothloop::app
