#pragma once
// Errors for bad input. Every message names the file, the field (a JSON path such as
// /lights/2/ies, or a record name for binary formats) and what is expected, so the user can fix it.
#include <stdexcept>
#include <string>

namespace smokevis {

class InputError : public std::runtime_error {
 public:
  InputError(const std::string& file, const std::string& field, const std::string& message)
      : std::runtime_error(format(file, field, message)), file_(file), field_(field), message_(message) {}
  const std::string& file() const { return file_; }
  const std::string& field() const { return field_; }
  const std::string& message() const { return message_; }  // what is wrong, without file and field

 private:
  static std::string format(const std::string& file, const std::string& field, const std::string& msg) {
    std::string s = file.empty() ? std::string("<input>") : file;
    if (!field.empty()) s += ": " + field;
    return s + ": " + msg;
  }
  std::string file_, field_, message_;
};

}  // namespace smokevis
