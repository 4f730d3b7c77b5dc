#include "pipeline/Prepare.h"

#include "core/Error.h"
#include "io/AnatomyFile.h"
#include "io/MyoHandTendons.h"
#include "io/SkeletonObj.h"
#include "organs/AnatomyBinding.h"
#include "organs/DefaultAnatomy.h"
#include "pipeline/OrganFields.h"
#include "skeleton/DefaultHand.h"
#include "skin/SkinBinding.h"
#include "skin/SkinLevelling.h"

#include <cmath>

namespace handvdb {

namespace {
// A bare stretch of forearm longer than this gets a warning: the built-in hand's forearm is
// shorter (5 mm bare), a scanned one far longer (MyoHand's bones: 203 mm).
constexpr double kBareForearmWarningMm = 30.0;
} // namespace

PreparedRig prepareRig(const PrepareOptions& options) {
    PreparedRig out;
    const auto bones =
        options.skeleton == "builtin" ? buildDefaultHandSkeleton() : readSkeleton(options.skeleton);
    try {
        out.rig = buildRig(bones, options.rig);
    } catch (const Error& e) {
        // buildRig speaks of "skeleton: ..."; name the file instead (one line, docs/errors.md).
        std::string what = e.what();
        const std::string generic = "skeleton: ";
        if (what.rfind(generic, 0) == 0) what.erase(0, generic.size());
        throw Error(
            (options.skeleton == "builtin" ? std::string("built-in skeleton") : options.skeleton) +
            ": " + what);
    }
    out.rig.source = options.skeleton;
    std::string from = options.anatomy;
    if (!options.myohandTendons.empty()) {
        from = options.myohandTendons;
        out.anatomy =
            readMyoHandTendons(options.myohandTendons, out.rig.bones[size_t(out.rig.root)].name,
                               options.myohandForearmBellies);
    } else if (options.anatomy == "builtin") {
        from = "built-in anatomy";
        out.anatomy = buildDefaultAnatomy(out.rig);
    } else if (options.anatomy != "none") {
        out.anatomy = readAnatomyFile(options.anatomy);
    }
    if (!out.anatomy.curves.empty()) out.rig.anatomy = bindAnatomy(out.anatomy, out.rig, from);
    if (options.skin == "builtin") {
        const auto internal =
            skinInternalField(out.rig, worldFromBone(out.rig, restPose(out.rig)), 4.0);
        out.rig.skin = bindSkin(out.rig, internal, internal->organs().front());
        levelSkin(*internal, out.rig);
        // The built-in anatomy's tendons start at most 80 mm up the forearm; over a longer one
        // the skin has only the bones to follow (docs/skin.md, Known limits).
        const bool builtinAnatomy = options.myohandTendons.empty() && options.anatomy == "builtin";
        const double bare = builtinAnatomy ? defaultAnatomyBareForearmMm(out.rig) : 0.0;
        if (bare > kBareForearmWarningMm)
            out.warnings.push_back(
                "the built-in anatomy leaves " + std::to_string(int(std::lround(bare))) +
                " mm of this forearm without tendons or muscles: the skin there wraps the bare "
                "forearm bones (docs/skin.md, Known limits); --myohand-tendons or an --anatomy "
                "file with forearm muscles gives it more to follow");
    } else if (options.skin != "none") {
        throw Error("--skin must be builtin or none, got '" + options.skin + "'");
    }
    return out;
}

} // namespace handvdb
