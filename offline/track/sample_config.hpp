// Reading a sample-preparation config (TOML). Every table and key is optional; the defaults
// are the seed paper's (see offline/track/README.md for the schema).
#pragma once

#include <string>

#include "track/sample.hpp"

namespace ts::track {

// Throws io::InputError naming the file and key path on bad input.
SampleConfig load_sample_config(const std::string& file);

}  // namespace ts::track
