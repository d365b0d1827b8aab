#pragma once
/// std::vector whose resize() leaves new elements of trivially constructible types
/// uninitialised (default-initialised) instead of zeroing them: for large arrays that are
/// written in full right after, in parallel, so that the first touch of each page (its page
/// fault and the kernel's zeroing) happens on the threads that fill it, not in a serial memset.
#include <memory>
#include <type_traits>
#include <utility>
#include <vector>

namespace ntraycer {

template <typename T>
struct DefaultInitAllocator : std::allocator<T> {
    using value_type = T;
    template <typename U>
    struct rebind {
        using other = DefaultInitAllocator<U>;
    };
    DefaultInitAllocator() noexcept = default;
    template <typename U>
    DefaultInitAllocator(const DefaultInitAllocator<U>&) noexcept {}
    template <typename U>
    void construct(U* p) noexcept(std::is_nothrow_default_constructible_v<U>) {
        ::new (static_cast<void*>(p)) U;  // default-initialisation: no zeroing
    }
    template <typename U, typename... Args>
    void construct(U* p, Args&&... args) {
        ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
    }
};

template <typename T>
using UninitVector = std::vector<T, DefaultInitAllocator<T>>;

}  // namespace ntraycer
