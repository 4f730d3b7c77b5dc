#pragma once
/// @file Fingerprint.h
/// @brief A 64-bit fingerprint (FNV-1a) of the exact bytes of some values: equal values give equal
/// fingerprints, and different ones differ but for a 2^-64 chance. Used to tell which primitives
/// of an organ changed between two frames (changedBounds in field/Field.h).

#include "core/Types.h"

#include <cstddef>
#include <cstdint>

namespace handvdb {

class Fingerprint {
  public:
    Fingerprint& addBytes(const void* data, size_t bytes) {
        const unsigned char* p = static_cast<const unsigned char*>(data);
        for (size_t i = 0; i < bytes; ++i) {
            hash_ ^= p[i];
            hash_ *= 0x100000001b3ull;
        }
        return *this;
    }
    Fingerprint& add(double v) { return addBytes(&v, sizeof v); }
    Fingerprint& add(uint64_t v) { return addBytes(&v, sizeof v); }
    /// An object's address: the same object, not equal contents (both frames must hold it).
    Fingerprint& add(const void* address) { return add(uint64_t(uintptr_t(address))); }
    Fingerprint& add(const Vec3& v) { return addBytes(v.data(), 3 * sizeof(double)); }
    Fingerprint& add(const Aabb& b) { return add(b.lo).add(b.hi); }
    Fingerprint& add(const Rigid& t) { return addBytes(t.matrix().data(), 16 * sizeof(double)); }

    /// Never 0, which FieldPrimitive::fingerprint() keeps for "unknown".
    uint64_t value() const { return hash_ == 0 ? 1 : hash_; }

  private:
    uint64_t hash_ = 0xcbf29ce484222325ull;
};

} // namespace handvdb
