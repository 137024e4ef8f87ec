#include "experiments/yaml_config.h"

#include <yaml-cpp/yaml.h>

#include <set>

#include "core/error.h"
#include "core/input_limits.h"
#include "core/text_file.h"

namespace hb {

namespace {

SourceMark MarkOf(const YAML::Node& node, const std::string& file) {
  const YAML::Mark m = node.Mark();
  // yaml-cpp reports 0-based lines (and -1 for nodes without a position).
  return SourceMark{file, m.line >= 0 ? m.line + 1 : 0, m.column >= 0 ? m.column + 1 : 0};
}

ConfigNode Convert(const YAML::Node& node, const std::string& file, NodeBudget* budget) {
  budget->Take();
  const SourceMark mark = MarkOf(node, file);
  switch (node.Type()) {
    case YAML::NodeType::Undefined:
    case YAML::NodeType::Null: return ConfigNode::Null(mark);
    case YAML::NodeType::Scalar: return ConfigNode::Scalar(node.Scalar(), mark);
    case YAML::NodeType::Sequence: {
      ConfigNode seq = ConfigNode::Sequence(mark);
      for (const YAML::Node& item : node) seq.Append(Convert(item, file, budget));
      return seq;
    }
    case YAML::NodeType::Map: {
      ConfigNode map = ConfigNode::Map(mark);
      std::set<std::string> seen;
      for (const auto& kv : node) {
        const SourceMark key_mark = MarkOf(kv.first, file);
        if (!kv.first.IsScalar())
          HB_THROW(key_mark.ToString(), ": map keys must be plain scalars");
        const std::string key = kv.first.Scalar();
        if (!seen.insert(key).second)
          HB_THROW(key_mark.ToString(), ": duplicate key '", key, "'");
        map.Set(key, Convert(kv.second, file, budget), key_mark);
      }
      return map;
    }
  }
  return ConfigNode::Null(mark);
}

}  // namespace

ConfigNode ParseYamlString(const std::string& text, const std::string& name) {
  return ReadingInput(name, [&] {
    YAML::Node root;
    try {
      root = YAML::Load(text);
    } catch (const YAML::Exception& e) {
      HB_THROW(name, ":", e.mark.line + 1, ":", e.mark.column + 1, ": YAML syntax error: ",
               e.msg);
    }
    NodeBudget budget(name);
    return Convert(root, name, &budget);
  });
}

ConfigNode LoadYamlFile(const std::string& path) {
  return ParseYamlString(ReadTextFile(path), path);
}

}  // namespace hb
