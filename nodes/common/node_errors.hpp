// The one way a node names itself and its parameter on an error from a format or a kernel.
// io/ and kernels/ throw UserError with what they know (the message, the file, a hint) and never
// the node, which they do not see; the node wraps the call in for_key(ctx, key, ...), which adds
// the node's id and the parameter (or port) the error is about.
#pragma once

#include <string>
#include <string_view>
#include <type_traits>

#include "core/errors.hpp"
#include "core/node_type.hpp"

namespace pf::node {

// Runs f(); a UserError from it that names no node gets ctx's node and a key: the one the error
// itself names (where().key, e.g. an openPMD record's attribute), else `key`. Keeps message, file
// and hint. `key` may also be a function of the error (const UserError&) -> std::string_view, for
// calls whose errors concern different parameters (a size limit against the file, say).
template <class Key, class F>
decltype(auto) for_key(const ComputeContext& ctx, Key&& key, F&& f) {
    try {
        return f();
    } catch (const UserError& e) {
        if (!e.where().node_id.empty()) throw;
        std::string k;
        if (!e.where().key.empty()) k = e.where().key;
        else if constexpr (std::is_invocable_v<Key, const UserError&>) k = std::string(key(e));
        else k = std::string(std::string_view(key));
        throw ctx.error(e.code(), k, e.message(), e.where().file, e.where().hint);
    }
}

}  // namespace pf::node
