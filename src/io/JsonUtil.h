#pragma once
/// @file JsonUtil.h
/// @brief Checked access to JSON documents: every failure names the file and the key path, in one
/// line, as handvdb::Error.

#include "core/Error.h"
#include "core/Types.h"

#include <nlohmann/json.hpp>

#include <string>

namespace handvdb {

/// @brief Parses a JSON file; throws "FILE: not valid JSON: ..." or "FILE: cannot open".
nlohmann::json readJsonFile(const std::string& path);

/// @brief Cursor into a JSON document that remembers where it is for error messages.
class JsonCursor {
  public:
    JsonCursor(const nlohmann::json& value, std::string file, std::string path = "")
        : value_(&value), file_(std::move(file)), path_(std::move(path)) {}

    const nlohmann::json& json() const { return *value_; }
    std::string where() const { return file_ + ": " + (path_.empty() ? "(top level)" : path_); }
    [[noreturn]] void fail(const std::string& what) const { throw Error(where() + ": " + what); }

    bool has(const std::string& key) const { return value_->is_object() && value_->contains(key); }
    JsonCursor operator[](const std::string& key) const;
    JsonCursor operator[](size_t index) const;
    size_t size() const; ///< array length (fails on non-arrays)
    bool isNull() const { return value_->is_null(); }

    double number() const; ///< finite number
    /// Whole number in [lo, hi] (fails on fractions and on values outside the range).
    long long integer(long long lo, long long hi) const;
    std::string string() const;
    bool boolean() const;
    Vec3 vec3() const; ///< [x, y, z] of finite numbers
    std::vector<double> numbers() const;
    std::vector<Vec3> vec3s() const;
    void requireObject() const;
    /// Fails naming the first key of this object that is not in `allowed`.
    void allowOnly(const std::vector<std::string>& allowed) const;

  private:
    const nlohmann::json* value_;
    std::string file_, path_;
};

inline nlohmann::json toJson(const Vec3& v) {
    return nlohmann::json::array({v.x(), v.y(), v.z()});
}

} // namespace handvdb
