// revreplay params: list every parameter (key, default, unit, range, meaning), or print a
// preset's resolved values as an .ini file.
#include <iostream>

#include "cli/common.hpp"
#include "common/errors.hpp"
#include "model/params.hpp"

namespace revreplay::cli {

int cmd_params(int argc, char** argv) {
  po::options_description desc("params options");
  desc.add_options()
      ("markdown", "print the parameter table as Markdown (docs/parameters.md)")
      ("ini", "print the resolved parameters of --preset (with --set applied) as an .ini file");
  add_model_options(desc);
  po::variables_map vm;
  if (!parse(argc, argv, desc, vm,
             "usage: revreplay params [--markdown | --ini [--preset NAME] [--set key=value ...]]"))
    return 0;
  if (vm.count("ini")) {
    std::cout << io::to_ini(resolve_model(vm).params);
    return 0;
  }
  // The table lists defaults; a model option without --ini would be silently ignored: check it
  // (a bad key or value is reported as such), then refuse.
  bool model_option = !vm["preset"].defaulted() || vm.count("set") || vm.count("config");
  for (const auto& [name, value] : vm)
    if (name != "preset" && name != "set" && name != "config" && name != "markdown" && !value.defaulted()) model_option = true;
  if (model_option) {
    resolve_model(vm);
    throw InputError("--preset, --config, --set and their shortcuts apply to --ini (print the resolved values); "
                     "without --ini `params` lists the defaults");
  }
  if (vm.count("markdown")) {
    std::cout << model::parameters_markdown();
    return 0;
  }
  const model::Params d = model::default_params();
  for (const auto& s : model::param_table())
    std::cout << s.key << " = " << model::format_value(s, d) << (s.unit.empty() ? "" : " " + s.unit) << "  "
              << model::allowed_text(s) << "  # " << s.doc << "\n";
  return 0;
}

}  // namespace revreplay::cli
