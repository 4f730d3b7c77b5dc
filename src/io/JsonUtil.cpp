#include "io/JsonUtil.h"

#include <algorithm>
#include <cmath>
#include <fstream>

namespace handvdb {

nlohmann::json readJsonFile(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw Error(path + ": cannot open");
    try {
        return nlohmann::json::parse(in);
    } catch (const nlohmann::json::parse_error& e) {
        // e.byte is the position of the problem; the library's text names it too.
        std::string what = e.what();
        const auto pos = what.find("] ");
        throw Error(
            path + ": not valid JSON: " + (pos == std::string::npos ? what : what.substr(pos + 2)));
    } catch (const nlohmann::json::exception& e) {
        // e.g. out_of_range 406 for a number too large for a double ("1e999").
        std::string what = e.what();
        const auto pos = what.find("] ");
        throw Error(
            path + ": not valid JSON: " + (pos == std::string::npos ? what : what.substr(pos + 2)));
    }
}

static const char* typeName(const nlohmann::json& j) {
    return j.type_name();
}

JsonCursor JsonCursor::operator[](const std::string& key) const {
    requireObject();
    if (!value_->contains(key)) fail("missing key '" + key + "'");
    return JsonCursor(value_->at(key), file_, path_.empty() ? key : path_ + "." + key);
}

JsonCursor JsonCursor::operator[](size_t index) const {
    if (!value_->is_array()) fail(std::string("expected an array, got ") + typeName(*value_));
    if (index >= value_->size()) fail("index " + std::to_string(index) + " out of range");
    return JsonCursor(value_->at(index), file_, path_ + "[" + std::to_string(index) + "]");
}

size_t JsonCursor::size() const {
    if (!value_->is_array()) fail(std::string("expected an array, got ") + typeName(*value_));
    return value_->size();
}

double JsonCursor::number() const {
    if (!value_->is_number()) fail(std::string("expected a number, got ") + typeName(*value_));
    const double v = value_->get<double>();
    if (!std::isfinite(v)) fail("number is not finite");
    return v;
}

long long JsonCursor::integer(long long lo, long long hi) const {
    const double v = number();
    if (v != std::floor(v) || v < double(lo) || v > double(hi))
        fail("expected a whole number in " + std::to_string(lo) + ".." + std::to_string(hi) +
             ", got " + value_->dump());
    return (long long)v;
}

std::string JsonCursor::string() const {
    if (!value_->is_string()) fail(std::string("expected a string, got ") + typeName(*value_));
    return value_->get<std::string>();
}

bool JsonCursor::boolean() const {
    if (!value_->is_boolean())
        fail(std::string("expected true or false, got ") + typeName(*value_));
    return value_->get<bool>();
}

Vec3 JsonCursor::vec3() const {
    if (!value_->is_array() || value_->size() != 3) fail("expected [x, y, z]");
    return Vec3((*this)[0].number(), (*this)[1].number(), (*this)[2].number());
}

std::vector<double> JsonCursor::numbers() const {
    std::vector<double> out(size());
    for (size_t i = 0; i < out.size(); ++i)
        out[i] = (*this)[i].number();
    return out;
}

std::vector<Vec3> JsonCursor::vec3s() const {
    std::vector<Vec3> out(size());
    for (size_t i = 0; i < out.size(); ++i)
        out[i] = (*this)[i].vec3();
    return out;
}

void JsonCursor::requireObject() const {
    if (!value_->is_object()) fail(std::string("expected an object, got ") + typeName(*value_));
}

void JsonCursor::allowOnly(const std::vector<std::string>& allowed) const {
    requireObject();
    for (auto it = value_->begin(); it != value_->end(); ++it)
        if (std::find(allowed.begin(), allowed.end(), it.key()) == allowed.end())
            fail("unknown key '" + it.key() + "'");
}

} // namespace handvdb
