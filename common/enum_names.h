#pragma once
/// The one name table of lyapac's enums: each public enum lists its values and their names once
/// (a constexpr array of EnumName), and its ToString / FromString, the scenario reader's and
/// writer's enum fields and the "expected ..." messages follow from that list.

#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>

namespace lyapac::common {

/// One value of an enum and its configuration name.
template <typename E>
struct EnumName {
  E value;
  std::string_view name;
};

/// An enum's name table, in the order names are listed in messages and help texts.
template <typename E>
using EnumTable = std::span<const EnumName<E>>;

/// The name of `value`, or "unknown" for a value outside the table. Allocation-free.
template <typename E>
constexpr std::string_view NameOf(EnumTable<E> table, E value) {
  for (const EnumName<E>& n : table) {
    if (n.value == value) return n.name;
  }
  return "unknown";
}

/// The value named `name`, or nullopt.
template <typename E>
constexpr std::optional<E> FindValue(EnumTable<E> table, std::string_view name) {
  for (const EnumName<E>& n : table) {
    if (n.name == name) return n.value;
  }
  return std::nullopt;
}

/// The names quoted and listed: "'a', 'b' or 'c'".
template <typename E>
std::string QuotedNames(EnumTable<E> table) {
  std::string s;
  for (std::size_t i = 0; i < table.size(); ++i) {
    if (i > 0) s += i + 1 == table.size() ? " or " : ", ";
    s += "'" + std::string(table[i].name) + "'";
  }
  return s;
}

/// The value named `name`. Throws std::invalid_argument "<field>: expected 'a', 'b' or 'c', got
/// '<name>'" when no value has that name.
template <typename E>
E ValueOf(EnumTable<E> table, std::string_view name, std::string_view field) {
  if (const std::optional<E> v = FindValue(table, name)) return *v;
  throw std::invalid_argument(std::string(field) + ": expected " + QuotedNames(table) + ", got '" +
                              std::string(name) + "'");
}

}  // namespace lyapac::common
