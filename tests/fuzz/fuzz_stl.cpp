// libFuzzer target: the STL reader (io/SkeletonObj readStl), binary and ASCII.
#include "FuzzUtil.h"
#include "io/SkeletonObj.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string path = handvdb::fuzz::writeInput(data, size, ".stl");
    handvdb::fuzz::expectCleanRejection(path, [&] { (void)handvdb::readStl(path); });
    return 0;
}
