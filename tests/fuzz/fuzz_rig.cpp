// libFuzzer target: the rig reader (io/RigFile readRigFile), with its bound anatomy.
#include "FuzzUtil.h"
#include "io/RigFile.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string path = handvdb::fuzz::writeInput(data, size, ".json");
    handvdb::fuzz::expectCleanRejection(path, [&] { (void)handvdb::readRigFile(path); });
    return 0;
}
