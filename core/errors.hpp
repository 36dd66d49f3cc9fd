// User errors carry where they happened (node id and type, port or parameter, file) and a hint.
// Internal invariants use assert(); user mistakes never do.
#pragma once

#include <stdexcept>
#include <string>

namespace pf {

enum class ErrorCode {
    BadGraph,       // malformed or invalid graph
    BadParameter,   // a parameter value is unusable for this input
    BadInput,       // an input port's data is unusable
    FileNotFound,
    BadFile,        // corrupt, wrong layout, wrong rank or dtype
    TooLarge,       // over a memory limit parameter
    WriteFailed,
    Cancelled,
    Internal,
};

const char* error_code_name(ErrorCode c);

struct ErrorContext {
    std::string node_id;
    std::string node_type;
    std::string key;   // what was wrong, as shown: "parameter 'file'", "input 'field'"
    std::string file;
    std::string hint;
};

class UserError : public std::runtime_error {
public:
    UserError(ErrorCode code, std::string message, ErrorContext where = {});

    ErrorCode code() const { return code_; }
    const std::string& message() const { return message_; }
    const ErrorContext& where() const { return where_; }
    ErrorContext& where() { return where_; }
    // One line: "node 'read' (SomeReader), parameter 'dataset', file 'a.h5': <message> (hint: ...)".
    std::string format() const;

private:
    ErrorCode code_;
    std::string message_;
    ErrorContext where_;
    std::string formatted_;
};

// Thrown by ComputeContext::check_cancelled(); the executor records the node as cancelled.
class Cancelled : public std::runtime_error {
public:
    Cancelled() : std::runtime_error("cancelled") {}
};

}  // namespace pf
