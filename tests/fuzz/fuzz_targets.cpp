// libFuzzer targets for every reader of user input. Each input must either be accepted or be
// rejected with revreplay::InputError (which names the file, line and key); anything else -
// another exception, a crash, a sanitizer report, a hang - is a bug.
//   fuzz_config      .ini text (presets, --config) and a --set override
//   fuzz_trajectory  trajectory CSV
//   fuzz_weights     weights CSV
//   fuzz_sweep       sweep file
//   fuzz_part        a run's part file (read back by --resume and merge)
//   fuzz_manifest    manifest.json as rerun reads it
#include <cstddef>
#include <cstdint>
#include <string>

#include "cli/common.hpp"
#include "common/errors.hpp"
#include "experiment/runner.hpp"
#include "experiment/sweep.hpp"
#include "io/config.hpp"
#include "io/csv.hpp"
#include "model/params.hpp"

namespace {
template <class F>
void guarded(F f) {
  try {
    f();
  } catch (const revreplay::InputError&) {
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
#if defined(FUZZ_CONFIG)
  guarded([&] {
    revreplay::model::Params p = revreplay::model::default_params();
    revreplay::io::apply_ini(p, text, "fuzz.ini");
    revreplay::model::validate(p);
  });
  guarded([&] {
    revreplay::model::Params p = revreplay::model::default_params();
    revreplay::io::apply_override(p, text, "--set");
  });
#elif defined(FUZZ_TRAJECTORY)
  guarded([&] { revreplay::io::parse_trajectory(text, "fuzz.csv"); });
#elif defined(FUZZ_WEIGHTS)
  guarded([&] { revreplay::io::parse_weights(text, "fuzz.csv", revreplay::model::kDefaultAction, revreplay::model::kDefaultGrid * revreplay::model::kDefaultGrid); });
#elif defined(FUZZ_SWEEP)
  guarded([&] { revreplay::experiment::parse_sweep(text, "fuzz.ini"); });
#elif defined(FUZZ_PART)
  guarded([&] {
    std::vector<revreplay::sim::TrialRecord> out;
    const std::string digest(64, 'a');
    revreplay::experiment::parse_part(text, "fuzz.csv", 1, 3, digest, out);
  });
#elif defined(FUZZ_MANIFEST)
  guarded([&] { revreplay::cli::parse_rerun_manifest(text, "fuzz.json"); });
#endif
  return 0;
}
