// SHA-256 of bytes and of files, through OpenSSL's libcrypto (EVP; SHA-NI where the CPU has it).
// Why SHA-256: it names an input file's content in a provenance record, so that a reproduction
// can tell "same file" from "same name, other content"; size and mtime alone cannot.
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>

namespace pf {

class Sha256 {
public:
    Sha256();
    ~Sha256();
    Sha256(const Sha256&) = delete;
    Sha256& operator=(const Sha256&) = delete;

    void update(const void* data, std::size_t bytes);
    // The digest as 64 lowercase hex digits; the object is spent afterwards.
    std::string hex_digest();

private:
    struct State;
    std::unique_ptr<State> state_;
};

// The SHA-256 of a file's bytes, read sequentially in large blocks. Throws std::runtime_error
// naming the file when it cannot be read; returns "" as soon as `stop` (asked between blocks of
// 4 MiB) says so.
std::string sha256_of_file(const std::filesystem::path& file, const std::function<bool()>& stop = {});

}  // namespace pf
