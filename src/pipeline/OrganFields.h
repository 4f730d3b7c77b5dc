#pragma once
/// @file OrganFields.h
/// @brief Every organ function a rig has, for one pose: the one place where organs are listed, so
/// that the renderer, the validator and (later) the sampler see the same set. World mm, negative
/// inside: bone, then tendon and muscle when the rig has an anatomy, then skin when it has one.

#include "field/Field.h"
#include "skeleton/Pose.h"
#include "skin/SkinField.h"

#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace handvdb {

/// @brief The internal structure of rig posed by worldFromBone: bone, then tendon and muscle
/// when the rig has an anatomy (the curves follow their bones and are pushed out of them).
/// marginMm: how far (mm) each primitive's box reaches beyond its surface, for sampling; the
/// organs' surfaces do not depend on it.
std::vector<std::pair<std::string, OrganField>>
internalOrganFields(const Rig& rig, const std::vector<Rigid>& worldFromBone, double marginMm);

/// @brief The internal structure the skin of rig is laid over, posed by worldFromBone: bone,
/// tendon and muscle built with bounds grown by skinInternalMarginMm(bandMarginMm), so that the
/// skin sees them from farther out than the sampler's band.
std::shared_ptr<const InternalField>
skinInternalField(const Rig& rig, const std::vector<Rigid>& worldFromBone, double bandMarginMm);

/// @brief The organs of rig in pose, in drawing order (bone, then tendon, muscle, skin as they
/// come), each as (name, field). marginMm dilates the primitives' bounds beyond their surface
/// (the sampler needs it to cover its narrow band; the renderer only needs it > 0). The fields
/// point into rig, which must outlive them. skinCache (optional, kept across frames) lets the
/// skin reuse the fits of regions that moved rigidly; skinStats receives the skin's figures.
std::vector<std::pair<std::string, OrganField>> organFields(const Rig& rig, const Pose& pose,
                                                            double marginMm = 4.0,
                                                            SkinFitCache* skinCache = nullptr,
                                                            SkinFrameStats* skinStats = nullptr);

/// @brief Keeps the organs named in wanted, in the order given (empty: all of them). A name the
/// rig has no organ for is a handvdb::Error listing the organs available, prefixed by command
/// (e.g. "render").
std::vector<std::pair<std::string, OrganField>>
selectOrgans(const std::vector<std::pair<std::string, OrganField>>& organs,
             const std::vector<std::string>& wanted, const std::string& command);

} // namespace handvdb
