// Whether this test binary was built with AddressSanitizer (EVB_SANITIZE=ON, or a fuzz build):
// then memory is laid out and timed differently, and a test that limits the address space or
// measures time must say so instead of failing for the wrong reason.
#pragma once

namespace evb::testing {

#if defined(__SANITIZE_ADDRESS__)
inline constexpr bool kBuiltWithAddressSanitizer = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
inline constexpr bool kBuiltWithAddressSanitizer = true;
#else
inline constexpr bool kBuiltWithAddressSanitizer = false;
#endif
#else
inline constexpr bool kBuiltWithAddressSanitizer = false;
#endif

}  // namespace evb::testing
