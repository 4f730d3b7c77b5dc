// libFuzzer target: the animation reader (animation/Animation readAnimationFile) against a small
// rig, and the poses it interpolates for the first few frames.
#include "FuzzUtil.h"
#include "animation/Animation.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    static const handvdb::Rig rig = handvdb::fuzz::smallRig();
    const std::string path = handvdb::fuzz::writeInput(data, size, ".json");
    handvdb::fuzz::expectCleanRejection(path, [&] {
        const handvdb::Animation a = handvdb::readAnimationFile(rig, path);
        for (int f = 1; f <= 4; ++f)
            (void)handvdb::poseAtFrame(rig, a, f);
    });
    return 0;
}
