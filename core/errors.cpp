#include "core/errors.hpp"

namespace pf {

const char* error_code_name(ErrorCode c) {
    switch (c) {
        case ErrorCode::BadGraph: return "bad-graph";
        case ErrorCode::BadParameter: return "bad-parameter";
        case ErrorCode::BadInput: return "bad-input";
        case ErrorCode::FileNotFound: return "file-not-found";
        case ErrorCode::BadFile: return "bad-file";
        case ErrorCode::TooLarge: return "too-large";
        case ErrorCode::WriteFailed: return "write-failed";
        case ErrorCode::Cancelled: return "cancelled";
        case ErrorCode::Internal: return "internal";
    }
    return "unknown";
}

UserError::UserError(ErrorCode code, std::string message, ErrorContext where)
    : std::runtime_error(message), code_(code), message_(std::move(message)), where_(std::move(where)) {}

std::string UserError::format() const {
    std::string out;
    auto sep = [&] {
        if (!out.empty()) out += ", ";
    };
    if (!where_.node_id.empty()) {
        out += "node '" + where_.node_id + "'";
        if (!where_.node_type.empty()) out += " (" + where_.node_type + ")";
    }
    if (!where_.key.empty()) {
        sep();
        out += where_.key;  // already says what it is: "parameter 'file'", "input 'field'"
    }
    if (!where_.file.empty()) {
        sep();
        out += "file '" + where_.file + "'";
    }
    if (!out.empty()) out += ": ";
    out += message_;
    if (!where_.hint.empty()) out += " (hint: " + where_.hint + ")";
    return out;
}

}  // namespace pf
