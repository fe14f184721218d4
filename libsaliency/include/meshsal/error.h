// meshsal/error.h: the exceptions every library function may throw.
//
// Every error carries a one-line, user-facing message (no trailing newline). The apps map each
// class to an exit code (see apps/cli.h and docs/cli.md).
#pragma once

#include <stdexcept>
#include <string>

namespace meshsal {

/// Base of every meshsal exception.
class Error : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

/// The input's content is unusable: malformed or empty file, non-finite coordinates, a mesh too
/// small for the request, a `.om` that lacks what an earlier stage writes.
class InputError : public Error {
public:
  using Error::Error;
};

/// A property a stage needs is absent or has the wrong type. `property()` names it, `stage()` names
/// the stage that writes it.
class MissingPropertyError : public InputError {
public:
  MissingPropertyError(const std::string& message, std::string property, std::string stage)
      : InputError(message), property_(std::move(property)), stage_(std::move(stage)) {}
  const std::string& property() const { return property_; }
  const std::string& stage() const { return stage_; }

private:
  std::string property_;
  std::string stage_;
};

/// A file or stream could not be opened, read or written.
class IOError : public Error {
public:
  using Error::Error;
};

/// An invalid option value passed to a library function.
class OptionError : public Error {
public:
  using Error::Error;
};

/// A numerical method failed (factorisation, eigensolver that did not converge, ...).
class SolverError : public Error {
public:
  using Error::Error;
};

}  // namespace meshsal
