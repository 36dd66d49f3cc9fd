// The samples of a field: a contiguous array of float or double that either owns its storage (a
// std::vector it adopted) or views memory someone else owns, kept alive by a shared owner handle.
// Why not std::vector: a vector cannot adopt foreign memory, and the Python module hands a numpy
// array to the engine without copying it (and the engine's results back to numpy the same way).
//
// Value semantics like std::vector: a copy is a deep copy (owned), a move transfers the storage.
// Inside a field (shared_ptr<const ScalarField3D>) the samples are const, whoever owns them.
#pragma once

#include <algorithm>
#include <cstddef>
#include <initializer_list>
#include <memory>
#include <vector>

namespace pf {

template <class T>
class SampleArray {
public:
    using value_type = T;
    using size_type = std::size_t;
    using iterator = T*;
    using const_iterator = const T*;

    SampleArray() = default;
    explicit SampleArray(std::size_t n) : SampleArray(std::vector<T>(n)) {}
    SampleArray(std::size_t n, const T& value) : SampleArray(std::vector<T>(n, value)) {}
    SampleArray(std::initializer_list<T> values) : SampleArray(std::vector<T>(values)) {}
    // Adopts the vector's storage: no copy (a moved vector keeps its buffer).
    SampleArray(std::vector<T>&& v) : own_(std::move(v)), data_(own_.data()), size_(own_.size()) {}  // NOLINT
    SampleArray(const std::vector<T>& v) : SampleArray(std::vector<T>(v)) {}                         // NOLINT

    // Views n samples at `data`, owned elsewhere; `owner` keeps them alive while this array (or
    // a field holding it) lives, and is released from whichever thread drops the last reference.
    static SampleArray external(T* data, std::size_t n, std::shared_ptr<void> owner) {
        SampleArray a;
        a.data_ = data;
        a.size_ = n;
        a.owner_ = std::move(owner);
        return a;
    }

    SampleArray(const SampleArray& o) : SampleArray(std::vector<T>(o.begin(), o.end())) {}
    SampleArray& operator=(const SampleArray& o) {
        if (this != &o) *this = SampleArray(o);
        return *this;
    }
    SampleArray(SampleArray&& o) noexcept { swap(o); }
    SampleArray& operator=(SampleArray&& o) noexcept {
        SampleArray tmp(std::move(o));
        swap(tmp);
        return *this;
    }

    T* data() { return data_; }
    const T* data() const { return data_; }
    std::size_t size() const { return size_; }
    bool empty() const { return size_ == 0; }
    T* begin() { return data_; }
    T* end() { return data_ + size_; }
    const T* begin() const { return data_; }
    const T* end() const { return data_ + size_; }
    T& operator[](std::size_t i) { return data_[i]; }
    const T& operator[](std::size_t i) const { return data_[i]; }
    T& front() { return data_[0]; }
    const T& front() const { return data_[0]; }
    T& back() { return data_[size_ - 1]; }
    const T& back() const { return data_[size_ - 1]; }

    // Whether the samples live in memory someone else owns (a numpy array, say).
    bool is_external() const { return owner_ != nullptr; }
    std::vector<T> to_vector() const { return std::vector<T>(begin(), end()); }

    friend bool operator==(const SampleArray& a, const SampleArray& b) {
        return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin());
    }
    friend bool operator==(const SampleArray& a, const std::vector<T>& b) {
        return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin());
    }

private:
    void swap(SampleArray& o) noexcept {
        own_.swap(o.own_);
        std::swap(data_, o.data_);
        std::swap(size_, o.size_);
        owner_.swap(o.owner_);
    }

    std::vector<T> own_;  // owned storage; empty when the samples are external
    T* data_ = nullptr;
    std::size_t size_ = 0;
    std::shared_ptr<void> owner_;  // keeps external samples alive
};

}  // namespace pf
