// libFuzzer target: the pose reader (skeleton/Pose readPoseFile) against a small rig.
#include "FuzzUtil.h"
#include "skeleton/Pose.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    static const handvdb::Rig rig = handvdb::fuzz::smallRig();
    const std::string path = handvdb::fuzz::writeInput(data, size, ".json");
    handvdb::fuzz::expectCleanRejection(path, [&] { (void)handvdb::readPoseFile(rig, path); });
    return 0;
}
