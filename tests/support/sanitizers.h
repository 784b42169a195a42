#pragma once
// MOTIF_TEST_SANITIZED_ALLOCATOR is 1 when a sanitizer owns malloc and operator new
// (AddressSanitizer, ThreadSanitizer, MemorySanitizer): tests must not replace them then.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define MOTIF_TEST_SANITIZED_ALLOCATOR 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
#define MOTIF_TEST_SANITIZED_ALLOCATOR 1
#endif
#endif
#ifndef MOTIF_TEST_SANITIZED_ALLOCATOR
#define MOTIF_TEST_SANITIZED_ALLOCATOR 0
#endif
