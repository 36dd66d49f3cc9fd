// Sanitizer settings built into the test binary (linked only in sanitizer builds), so they hold
// however the tests are started: any report fails the run, and TBB's header false positive is
// suppressed (see ubsan.supp).
extern "C" const char* __asan_default_options() { return "detect_leaks=1:abort_on_error=1"; }

extern "C" const char* __ubsan_default_options() {
    return "halt_on_error=1:print_stacktrace=1:suppressions=" PLASMAFLOW_UBSAN_SUPPRESSIONS;
}
