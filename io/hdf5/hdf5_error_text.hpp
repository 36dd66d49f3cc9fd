// The innermost message on this thread's HDF5 error stack, in one line ("" when the stack is
// empty); call it right after the failing call, before another API call clears the stack.
// Header-only and HDF5-only, so that the reader helper (hdf5_reader_main.cpp), which links HDF5
// alone, words its errors as hdf5_file.cpp does.
#pragma once

#include <hdf5.h>

#include <algorithm>
#include <string>

namespace pf::h5 {

inline std::string innermost_message() {
    std::string msg;
    const auto keep_innermost = [](unsigned n, const H5E_error2_t* err, void* data) -> herr_t {
        if (n != 0 || !err) return 0;
        auto* out = static_cast<std::string*>(data);
        if (err->desc && *err->desc) {
            *out = err->desc;
        } else {
            char buf[256] = {};
            if (H5Eget_msg(err->min_num, nullptr, buf, sizeof buf) > 0) *out = buf;
        }
        return 0;
    };
    H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, keep_innermost, &msg);
    std::replace(msg.begin(), msg.end(), '\n', ' ');
    return msg;
}

}  // namespace pf::h5
