// Large allocations on transparent huge pages.
//
// The renderer's big arrays (primitives, BVH nodes, the builder's records, films) are written
// once right after they are allocated, so every 4 KiB page costs a page fault, a large part of
// a big BVH build on a virtual machine. Allocations of 2 MiB and more are therefore placed at
// 2 MiB alignment and marked MADV_HUGEPAGE, so one fault maps 2 MiB (Linux with THP in
// "madvise" or "always" mode; elsewhere the advice is ignored and nothing changes). Everything
// else is plain malloc. This file replaces the global operator new/delete and is compiled into each
// executable (an INTERFACE source of ntraycer_lib); sanitizer and fuzz builds keep their own
// allocators and skip it.
#include <sys/mman.h>

#include <cstddef>
#include <cstdlib>
#include <new>

namespace {

constexpr std::size_t kHuge = std::size_t(2) << 20;

void* allocate(std::size_t size, std::size_t align) {
    if (size == 0) size = 1;
    void* p;
    if (size >= kHuge) {
        std::size_t rounded = (size + kHuge - 1) & ~(kHuge - 1);
        p = std::aligned_alloc(kHuge, rounded);
        if (p) madvise(p, rounded, MADV_HUGEPAGE);  // advice only: failure changes nothing
    } else if (align <= alignof(std::max_align_t)) {
        p = std::malloc(size);
    } else {
        p = std::aligned_alloc(align, (size + align - 1) & ~(align - 1));
    }
    if (!p) throw std::bad_alloc();
    return p;
}

}  // namespace

void* operator new(std::size_t size) { return allocate(size, alignof(std::max_align_t)); }
void* operator new[](std::size_t size) { return allocate(size, alignof(std::max_align_t)); }
void* operator new(std::size_t size, std::align_val_t a) { return allocate(size, std::size_t(a)); }
void* operator new[](std::size_t size, std::align_val_t a) {
    return allocate(size, std::size_t(a));
}
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
    try {
        return allocate(size, alignof(std::max_align_t));
    } catch (...) {
        return nullptr;
    }
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
    try {
        return allocate(size, alignof(std::max_align_t));
    } catch (...) {
        return nullptr;
    }
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
