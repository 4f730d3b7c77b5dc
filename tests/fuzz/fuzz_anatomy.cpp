// libFuzzer target: the anatomy readers on the same bytes: handvdb anatomy files
// (io/AnatomyFile readAnatomyFile) and MyoHand tendons.json (io/MyoHandTendons).
#include "FuzzUtil.h"
#include "io/AnatomyFile.h"
#include "io/MyoHandTendons.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string path = handvdb::fuzz::writeInput(data, size, ".json");
    handvdb::fuzz::expectCleanRejection(path, [&] { (void)handvdb::readAnatomyFile(path); });
    handvdb::fuzz::expectCleanRejection(path,
                                        [&] { (void)handvdb::readMyoHandTendons(path, "radius"); });
    return 0;
}
