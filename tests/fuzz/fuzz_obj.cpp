// libFuzzer target: the OBJ skeleton reader (io/SkeletonObj readSkeletonObj).
#include "FuzzUtil.h"
#include "io/SkeletonObj.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string path = handvdb::fuzz::writeInput(data, size, ".obj");
    handvdb::fuzz::expectCleanRejection(path, [&] { (void)handvdb::readSkeletonObj(path); });
    return 0;
}
