#include "experiments/commands.h"

#include <iomanip>

#include "core/keypoint_set.h"
#include "core/rig_io.h"
#include "core/version.h"

namespace hb {

void PrintVersion(std::ostream& out) {
  out << "handbench " << HandbenchVersion() << " (git " << GitRevision() << ")\n";
  for (const auto& [lib, version] : DependencyVersions()) {
    if (lib == "handbench" || lib == "git_revision") continue;
    out << "  " << std::left << std::setw(14) << lib << version << "\n";
  }
}

namespace {

template <typename Registry>
void PrintFamily(const Registry& registry, const std::string& title, std::ostream& out) {
  out << title << ":\n";
  if (registry.entries().empty()) out << "  (none registered)\n";
  for (const auto& e : registry.entries()) {
    out << "  " << e.name << " - " << e.summary << "\n";
    for (const FieldInfo& f : e.options) {
      out << "      " << f.name << " (" << f.type << ", default " << f.default_value;
      if (!f.unit.empty()) out << " " << f.unit;
      out << "): " << f.doc;
      if (!f.rule.empty()) out << " [" << f.rule << "]";
      out << "\n";
    }
  }
}

}  // namespace

void PrintPluginList(const Plugins& plugins, std::ostream& out) {
  PrintFamily(plugins.detectors, "Detectors", out);
  out << "\n";
  PrintFamily(plugins.methods, "Methods", out);
  out << "\nKeypoint sets (built in; data.keypoints: NAME):\n" << KeypointSet::DescribeBuiltins();
}

namespace {

void PrintRigFindings(const Rig& rig, const std::string& path, std::ostream& out) {
  for (const RigFinding& f : CheckRigPlausible(rig, path))
    out << "warning: " << f.message
        << (f.severity == RigFindingSeverity::kError ? " (an experiment stops on this)" : "")
        << "\n";
}

}  // namespace

void RigShow(const std::string& path, const std::string& format, std::ostream& out,
             const std::string& units) {
  const Rig rig = ReadRig(path, RigFormatFromName(format), units);
  out << path << ": " << rig.size() << " camera" << (rig.size() == 1 ? "" : "s") << "\n";
  out << DescribeRig(rig);
  PrintRigFindings(rig, path, out);
}

void RigConvert(const std::string& in, const std::string& in_format, const std::string& out,
                const std::string& out_format, std::ostream& log, const std::string& units) {
  const Rig rig = ReadRig(in, RigFormatFromName(in_format), units);
  PrintRigFindings(rig, in, log);
  WriteRig(rig, out, RigFormatFromName(out_format));
  log << "wrote " << rig.size() << " camera" << (rig.size() == 1 ? "" : "s") << " to " << out
      << (units == "auto" ? "" : " (translations in metres)") << "\n";
}

}  // namespace hb
