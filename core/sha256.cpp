#include "core/sha256.hpp"

#include <fcntl.h>
#include <openssl/evp.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <vector>

namespace pf {

struct Sha256::State {
    EVP_MD_CTX* ctx = nullptr;
};

Sha256::Sha256() : state_(std::make_unique<State>()) {
    state_->ctx = EVP_MD_CTX_new();
    if (!state_->ctx || EVP_DigestInit_ex(state_->ctx, EVP_sha256(), nullptr) != 1)
        throw std::runtime_error("SHA-256: OpenSSL could not start a digest");
}

Sha256::~Sha256() { EVP_MD_CTX_free(state_->ctx); }

void Sha256::update(const void* data, std::size_t bytes) {
    if (bytes > 0 && EVP_DigestUpdate(state_->ctx, data, bytes) != 1)
        throw std::runtime_error("SHA-256: OpenSSL digest update failed");
}

std::string Sha256::hex_digest() {
    unsigned char md[EVP_MAX_MD_SIZE];
    unsigned int n = 0;
    if (EVP_DigestFinal_ex(state_->ctx, md, &n) != 1) throw std::runtime_error("SHA-256: OpenSSL digest failed");
    static const char* hex = "0123456789abcdef";
    std::string out;
    out.reserve(2 * n);
    for (unsigned int i = 0; i < n; ++i) {
        out += hex[md[i] >> 4];
        out += hex[md[i] & 15];
    }
    return out;
}

std::string sha256_of_file(const std::filesystem::path& file, const std::function<bool()>& stop) {
    const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) throw std::runtime_error("cannot open " + file.string() + " to hash it: " + std::strerror(errno));
    // Sequential reads: the kernel reads ahead, and the pages stay cached for the reader that
    // runs at the same time.
    ::posix_fadvise(fd, 0, 0, POSIX_FADV_SEQUENTIAL);
    Sha256 h;
    std::vector<unsigned char> block(std::size_t{4} << 20);
    for (;;) {
        if (stop && stop()) {
            ::close(fd);
            return {};
        }
        const ssize_t got = ::read(fd, block.data(), block.size());
        if (got == 0) break;
        if (got < 0) {
            if (errno == EINTR) continue;
            const int e = errno;
            ::close(fd);
            throw std::runtime_error("cannot read " + file.string() + " to hash it: " + std::strerror(e));
        }
        h.update(block.data(), static_cast<std::size_t>(got));
    }
    ::close(fd);
    return h.hex_digest();
}

}  // namespace pf
