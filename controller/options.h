#pragma once
/// Controller options as named sections. Each options struct names its fields once, in its
/// Visit(OptionsArchive*) (the pattern of Drake's Serialize(Archive*)); reading a scenario's
/// section, naming the field of a bad value and writing the section back all follow from that
/// one list. Which sections exist is the registry's business (controller/registry.h): the
/// scenario module reads and writes whatever sections the registered controllers bring, and
/// lists no controller's options itself.

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "common/enum_names.h"

namespace lyapac::controller {

/// A visitor over the fields of an options struct. The scenario reader (which fills the fields
/// present in its YAML section and throws std::invalid_argument naming "section.key" on a bad
/// value) and writer (which emits every field) implement it.
class OptionsArchive {
 public:
  virtual ~OptionsArchive() = default;
  /// A finite number.
  virtual void Number(std::string_view key, double* value) = 0;
  /// An integer in [min, max].
  virtual void Integer(std::string_view key, int* value, int min, int max) = 0;
  /// true or false.
  virtual void Flag(std::string_view key, bool* value) = 0;
  /// A list of exactly value.size() finite numbers.
  virtual void Numbers(std::string_view key, std::span<double> value) = 0;
  /// A name; returns true when the archive read one into *value (a reader that found the key).
  virtual bool Text(std::string_view key, std::string* value) = 0;
  /// The full name of a field of this section ("actor_critic.activation"), for messages.
  virtual std::string Field(std::string_view key) const = 0;

  /// An enum field through its name table (common/enum_names.h); a name outside the table
  /// throws std::invalid_argument "section.key: expected 'a' or 'b', got 'c'".
  template <typename E>
  void Enum(std::string_view key, E* value, common::EnumTable<E> names) {
    std::string name(common::NameOf(names, *value));
    if (Text(key, &name)) *value = common::ValueOf(names, name, Field(key));
  }
};

/// One section of controller options, type-erased so that a scenario holds every registered
/// controller's options without naming their types.
class OptionsSection {
 public:
  virtual ~OptionsSection() = default;
  virtual std::unique_ptr<OptionsSection> Clone() const = 0;
  /// Visits every field (reading or writing them).
  virtual void Visit(OptionsArchive* archive) = 0;
  /// Checks the values; *why names the first invalid field ("section.key: expected ...").
  virtual bool IsValid(std::string* why) const = 0;
  /// Identifies the options type (OptionsTypeTag<O>()).
  virtual const void* type_tag() const = 0;
};

/// A unique address per options type.
template <typename O>
const void* OptionsTypeTag() {
  static const char tag = 0;
  return &tag;
}

/// The section holding an O: O needs `void Visit(OptionsArchive*)` and `bool IsValid(std::string*)
/// const`.
template <typename O>
class OptionsSectionOf final : public OptionsSection {
 public:
  explicit OptionsSectionOf(O value = O()) : options(std::move(value)) {}
  std::unique_ptr<OptionsSection> Clone() const override {
    return std::make_unique<OptionsSectionOf<O>>(options);
  }
  void Visit(OptionsArchive* archive) override { options.Visit(archive); }
  bool IsValid(std::string* why) const override { return options.IsValid(why); }
  const void* type_tag() const override { return OptionsTypeTag<O>(); }

  O options;
};

/// The options of every registered controller, one section per YAML key ("actor_critic", "clik",
/// …) in the registry's order, each holding its defaults until a scenario sets it. A value type:
/// a copy clones every section.
class ControllerOptions {
 public:
  /// Every registered section at its defaults (controller/registry.h).
  ControllerOptions();
  ControllerOptions(const ControllerOptions& other);
  ControllerOptions& operator=(const ControllerOptions& other);
  ControllerOptions(ControllerOptions&&) noexcept = default;
  ControllerOptions& operator=(ControllerOptions&&) noexcept = default;
  ~ControllerOptions();

  /// The options of type O. Throws std::logic_error when no registered section holds an O.
  template <typename O>
  const O& Get() const {
    return static_cast<const OptionsSectionOf<O>&>(FindByType(OptionsTypeTag<O>())).options;
  }
  template <typename O>
  O& Mutable() {
    return static_cast<OptionsSectionOf<O>&>(FindByType(OptionsTypeTag<O>())).options;
  }

  /// The sections, in registry order, with their YAML keys.
  std::size_t size() const { return sections_.size(); }
  std::string_view name(std::size_t i) const { return sections_[i].first; }
  OptionsSection& section(std::size_t i) { return *sections_[i].second; }
  const OptionsSection& section(std::size_t i) const { return *sections_[i].second; }
  /// The section named `name`, or nullptr.
  OptionsSection* Find(std::string_view name);

  /// Checks every section; throws std::invalid_argument with the first section's message.
  void Validate() const;

 private:
  const OptionsSection& FindByType(const void* tag) const;
  OptionsSection& FindByType(const void* tag);

  std::vector<std::pair<std::string, std::unique_ptr<OptionsSection>>> sections_;
};

}  // namespace lyapac::controller
