// libFuzzer entry (tests/fuzz/CMakeLists.txt builds it twice, with FUZZ_DISPERSION or not): every input is
// given to one loader; ConfigError is its answer to bad input, anything else aborts, so libFuzzer keeps
// the input as a crash.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "core/errors.hpp"
#include "tests/fuzz/fuzz_inputs.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
#ifdef FUZZ_DISPERSION
    ppsim::fuzz::loadDispersionText(text);
#else
    ppsim::fuzz::loadModelText(text);
#endif
  } catch (const ppsim::ConfigError&) {
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz: the loader threw %s, not ConfigError\n", e.what());
    std::abort();
  }
  return 0;
}
