#pragma once

// Registry<Interface>: name -> factory for one plugin family (docs/architecture.md s.6).
// Registration is explicit (RegisterBuiltinDetectors(&registry) in
// experiments/), never static self-registration, so nothing is silently
// dropped by the linker. A factory builds a plugin from its options node,
// applying the plugin's Options field list (unknown keys are errors) and
// Options::Check().

#include <functional>
#include <memory>
#include <set>
#include <string>
#include <type_traits>
#include <vector>

#include "core/config.h"
#include "core/error.h"
#include "core/options.h"

namespace hb {

// Keys of a plugin entry that are not options of the plugin itself.
inline const std::set<std::string>& PluginMetaKeys() {
  static const std::set<std::string> keys = {"name", "plugin"};
  return keys;
}

template <typename Interface>
class Registry {
 public:
  using Factory = std::function<std::unique_ptr<Interface>(const ConfigNode& options)>;
  struct Entry {
    std::string name;
    std::string summary;  // one line, for `handbench list`
    Factory create;
    std::vector<FieldInfo> options;  // with defaults, units, rules
    // The options node after defaults and Check(): what the plugin will run
    // with, used for task ids and the effective-config dump. Throws like create.
    std::function<ConfigNode(const ConfigNode& options)> effective;
  };

  // family names the kind of plugin in messages: "detector", "method".
  explicit Registry(std::string family) : family_(std::move(family)) {}

  void Add(Entry entry) {
    HB_CHECK(Find(entry.name) == nullptr, "duplicate ", family_, " '", entry.name, "'");
    entries_.push_back(std::move(entry));
  }

  const Entry* Find(const std::string& name) const {
    for (const Entry& e : entries_)
      if (e.name == name) return &e;
    return nullptr;
  }

  // Throws "Unknown method 'two_stag'. Did you mean 'two_stage'? Known: ...".
  const Entry& Get(const std::string& name) const {
    const Entry* e = Find(name);
    if (!e) HB_THROW(UnknownNameMessage(family_, name, Names()));
    return *e;
  }

  std::unique_ptr<Interface> Create(const std::string& name, const ConfigNode& options) const {
    return Get(name).create(options);
  }

  std::vector<std::string> Names() const {
    std::vector<std::string> names;
    for (const Entry& e : entries_) names.push_back(e.name);
    return names;
  }
  const std::vector<Entry>& entries() const { return entries_; }
  const std::string& family() const { return family_; }

 private:
  std::string family_;
  std::vector<Entry> entries_;
};

// A plugin's options from its config node into *options (default
// constructed): every key applied to the defaults (a preset first, where the
// field list has one: OptionFields::Preset), then Check().
template <typename Options>
void ReadPluginOptions(const ConfigNode& node, Options* options) {
  Options::Fields().Apply(node, options, PluginMetaKeys());
  options->Check();
}

// Registers plugin Impl, constructible from Options, where Options has
// `static const OptionFields<Options>& Fields()` and `void Check() const`
// (see ReadPluginOptions). The effective options
// dumped for task ids are the ones the plugin runs with.
template <typename Impl, typename Options, typename Interface>
void RegisterPlugin(Registry<Interface>* registry, const std::string& name,
                    const std::string& summary) {
  registry->Add({name, summary,
                 [](const ConfigNode& node) -> std::unique_ptr<Interface> {
                   Options options;
                   ReadPluginOptions(node, &options);
                   return std::make_unique<Impl>(options);
                 },
                 Options::Fields().Describe(),
                 [](const ConfigNode& node) {
                   Options options;
                   ReadPluginOptions(node, &options);
                   return Options::Fields().Dump(options);
                 }});
}

}  // namespace hb
