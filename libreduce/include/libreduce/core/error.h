// The few exception types of the project. I/O boundaries throw these with the
// file, line and offending value; a library never calls exit. Each app's main
// catches them and prints "tool: error: <what()>".
#pragma once

#include <stdexcept>
#include <string>

namespace bsdf {

// Where in an input something was found. line 0 means "no line" (binary input,
// whole-file problems); an empty file means standard input or an in-memory text.
struct FileLoc {
    std::string file;
    long line = 0;
    std::string str() const {
        std::string s;
        s.append(file.empty() ? "<stdin>" : file.c_str());
        if (line > 0) s.append(":").append(std::to_string(line));
        return s;
    }
};

// Malformed or unusable input: bad syntax, wrong counts, NaN, missing files.
class InputError : public std::runtime_error {
public:
    InputError(const FileLoc& loc, const std::string& msg)
        : std::runtime_error(loc.str() + ": " + msg), loc_(loc), msg_(msg) {}
    explicit InputError(const std::string& msg) : std::runtime_error(msg), msg_(msg) {}
    const FileLoc& loc() const { return loc_; }
    const std::string& message() const { return msg_; }

private:
    FileLoc loc_;
    std::string msg_;
};

// A request that cannot be satisfied as asked: impossible options, a grid too
// large for memory, a query outside a component's domain.
class UsageError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// A long computation stopped on request (GenerateConfig::cancel): nothing was
// written.
class Cancelled : public std::runtime_error {
public:
    Cancelled() : std::runtime_error("cancelled") {}
};

}  // namespace bsdf
