#pragma once
/// @file Error.h
/// @brief The one exception type handvdb throws for bad input or failed steps. Its message is a
/// single line meant for the user ("FILE:LINE: what is wrong"); the CLI prints it and exits 1.

#include <stdexcept>
#include <string>

namespace handvdb {

/// @brief `text` with every control character (bytes below 0x20, and 0x7F) written as an escape:
/// `\n`, `\r`, `\t`, or `\xNN`. Messages quote names and keys from the input (a JSON key may hold
/// "\n", an OBJ group name a carriage return), and the message must stay one printable line.
std::string escapeControlCharacters(const std::string& text);

class Error : public std::runtime_error {
  public:
    /// The message is stored with its control characters escaped (escapeControlCharacters).
    explicit Error(const std::string& message)
        : std::runtime_error(escapeControlCharacters(message)) {}
};

} // namespace handvdb
