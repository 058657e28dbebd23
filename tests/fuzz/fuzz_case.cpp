// libFuzzer target: the case-file parser. Any byte string is fed to load_case_from_string as YAML;
// the contract (case_file.h) is that it returns a CaseConfig or throws CaseError, and nothing else:
// no other exception, no crash, no sanitizer report. Build: tools/fuzz.sh (clang, -fsanitize=fuzzer).
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "case_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    tiledem::CaseConfig c = tiledem::load_case_from_string(text, "fuzz.yaml", "/nonexistent-fuzz-dir");
    (void)c;
  } catch (const tiledem::CaseError& e) {
    // The documented refusal. Every message names the file.
    const std::string what = e.what();
    if (what.find("fuzz.yaml") == std::string::npos) {
      std::fprintf(stderr, "CaseError without the file name: %s\n", what.c_str());
      std::abort();
    }
  }
  // Any other exception escapes and libFuzzer reports it as a crash (uncaught exception -> abort).
  return 0;
}
