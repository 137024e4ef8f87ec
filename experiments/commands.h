#pragma once

// Library side of the CLI subcommands (kept out of cli.cc so that CLI11 is
// compiled in one file only and the commands can be tested directly).

#include <ostream>
#include <string>

#include "experiments/builtin_plugins.h"

namespace hb {

// `handbench version`: version, git revision, dependency versions.
void PrintVersion(std::ostream& out);
// `handbench list`: every registered plugin, its summary and its options.
void PrintPluginList(const Plugins& plugins, std::ostream& out);
// `handbench rig show FILE [--units U]`: the rig (core/rig_io.h DescribeRig),
// then a "warning: " line for each plausibility finding (CheckRigPlausible),
// errors included: showing a rig never fails on them.
void RigShow(const std::string& path, const std::string& format, std::ostream& out,
             const std::string& units = "auto");
// `handbench rig convert IN OUT [--units U]`: reads IN (translations in
// `units`, see ReadRig), writes OUT in metres; the plausibility findings are
// printed as warnings to `log`.
void RigConvert(const std::string& in, const std::string& in_format, const std::string& out,
                const std::string& out_format, std::ostream& log,
                const std::string& units = "auto");

}  // namespace hb
