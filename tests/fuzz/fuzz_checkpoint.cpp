// libFuzzer harness for the checkpoint reader: any bytes must either restore into a simulation or
// be refused with a CheckpointError (or a ConfigError for the case text a checkpoint carries).
// Any other exception, a crash, or a sanitizer report is a bug. Each input is read twice: as a
// whole file (almost always refused by the frame's checksum), and as the payload of a correctly
// framed file, so that the search reaches the reader behind the checksum.
//
//   cmake --preset fuzz && cmake --build --preset fuzz --target fuzz_checkpoint
//   build-fuzz/bin/fuzz_checkpoint -max_total_time=600 build-fuzz/checkpoint-corpus build-fuzz/checkpoint-seeds
#include <cstddef>
#include <cstdint>
#include <string>

#include "spam/app/run_case.hpp"
#include "spam/core/archive.hpp"

namespace {
void read(const std::string& bytes) {
  try {
    spam::app::check_checkpoint(bytes, "fuzz.bin");
  } catch (const spam::CheckpointError&) {
    // a clear refusal: what the reader must do with a damaged or foreign checkpoint
  } catch (const spam::ConfigError&) {
    // the case text inside was refused by the case loader
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  read(bytes);
  read(spam::frame_checkpoint(bytes));
  return 0;
}
