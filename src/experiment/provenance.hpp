// Provenance of results: every part file (one experiment's trials) carries the SHA-256 digest of
// the configuration that produced it - the binary's version, every resolved parameter, the seed,
// the trial count and the experiment's random-stream ids - and every run or sweep directory holds
// provenance.json with the same items per condition. --resume and merge compare them before
// anything is written, and a mismatch names the first differing key.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "model/params.hpp"

namespace revreplay::experiment {

struct Provenance {
  std::vector<std::pair<std::string, std::string>> items;  // in a fixed order
  std::string digest;                                      // SHA-256 of "key=value\n" lines
};

// The configuration of one condition's experiments (`condition` and `shared_condition` are the
// random-stream ids of sim::ExperimentSpec); `run_items` are the run's own items after the
// streams (what it records: a resume must not mix recorded and unrecorded experiments, and
// recording changes CVODE's event location, docs/cli.md).
using Items = std::vector<std::pair<std::string, std::string>>;
Provenance make_provenance(const model::Params& p, std::uint64_t seed, int trials, std::uint64_t condition,
                           std::uint64_t shared_condition, const Items& run_items = {});

// "" if equal; otherwise "key = A there, B now" for the first differing key (and how many more).
std::string first_difference(const Provenance& there, const Provenance& now);

// DIR/provenance.json: {condition name: provenance}. Written atomically.
void write_provenance(const std::string& dir, const std::map<std::string, Provenance>& conditions);
// Empty if the file does not exist; InputError if it cannot be read or parsed.
std::map<std::string, Provenance> read_provenance(const std::string& dir);

// Checks that `dir` may be resumed by (or merged as) `conditions`: its provenance.json, if any,
// agrees on every condition it lists. InputError naming the first differing key otherwise.
void check_provenance(const std::string& dir, const std::map<std::string, Provenance>& conditions,
                      const std::string& what);

}  // namespace revreplay::experiment
