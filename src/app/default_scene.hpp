#pragma once
/// \file The built-in default scene (the text of scenes/pour.toml, embedded at build time).

namespace cascade::app {
extern const char* const kDefaultScene;
}
