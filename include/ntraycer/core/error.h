#pragma once
/// The kinds of error a command reports, each a type that decides the exit code (bad input and
/// unreadable or unwritable files 1, usage 2, internal 3), and internal invariant checks
/// (NT_CHECK).
#include <stdexcept>
#include <string>

namespace ntraycer {

/// Bad input: a scene, mesh or image the user gave us. The message is complete and printable,
/// one problem per line, each "file:line:col: /json/pointer: what was expected, what was found".
class SceneError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// A file could not be read or written (output image, mesh, ...); the message names the file.
class IoError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// A command used wrongly: an unknown or out-of-range value, flags that do not combine, an
/// output format that does not exist (exit code 2).
class UsageError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// Thrown by NT_CHECK: a bug in ntraycer, never the user's fault.
class InternalError : public std::logic_error {
public:
    using std::logic_error::logic_error;
};

[[noreturn]] void check_failed(const char* expr, const char* file, int line);

}  // namespace ntraycer

/// After a switch that returns in the case of every enumerator: the value is one of them.
#define NT_UNREACHABLE() __builtin_unreachable()

/// Internal invariant, checked in every build type.
#define NT_CHECK(x) ((x) ? (void)0 : ::ntraycer::check_failed(#x, __FILE__, __LINE__))
#ifndef NDEBUG
/// Internal invariant, checked in debug builds only.
#define NT_DCHECK(x) NT_CHECK(x)
#else
#define NT_DCHECK(x) ((void)0)
#endif
