#pragma once
/// @file Error.h
/// @brief The one exception type handvdb throws for bad input or failed steps. Its message is a
/// single line meant for the user ("FILE:LINE: what is wrong"); the CLI prints it and exits 1.

#include <stdexcept>
#include <string>

namespace handvdb {

class Error : public std::runtime_error {
  public:
    explicit Error(const std::string& message) : std::runtime_error(message) {}
};

} // namespace handvdb
