// Sanitizer settings built into every executable of a sanitizer build (the CLI and the tests), so
// they hold however the program is started: any report stops the process with a non-zero exit
// (abort, which also ends a process whose main thread is already exiting when a worker reports),
// and only the suppressions written here and in tests/tsan.supp (each one explained) apply.
#if defined(PLASMAFLOW_ASAN)
// use_sigaltstack=0: LLVM, loaded by the OpenCL ICD of PoCL (the CPU device the OpenCL tests use),
// gives each thread that calls into it an alternate signal stack of its own, allocated with
// malloc; ASan, which otherwise installs one per thread, then munmaps LLVM's at thread exit, fails
// ("failed to deallocate ... unable to unmap", a CHECK in UnsetAlternateSignalStack) and aborts a
// process that did nothing wrong. Without its own alternate stacks ASan still reports everything
// but a stack overflow's backtrace. Nothing is suppressed.
extern "C" const char* __asan_default_options() {
    return "detect_leaks=1:halt_on_error=1:abort_on_error=1:use_sigaltstack=0";
}

// Mesa's OSMesa keeps a small framebuffer record for every context made current and never frees
// it (osmesa.c: osmesa_destroy_buffer is "unused for now"): about 200 bytes per context, in
// libOSMesa, not ours to fix. Nothing of plasmaflow is suppressed.
extern "C" const char* __lsan_default_suppressions() { return "leak:libOSMesa.so\n"; }

extern "C" const char* __ubsan_default_options() {
    return "halt_on_error=1:abort_on_error=1:print_stacktrace=1";
}
#endif

#if defined(PLASMAFLOW_TSAN)
extern "C" const char* __tsan_default_options() {
    return "halt_on_error=1:abort_on_error=1:second_deadlock_stack=1:history_size=4:suppressions="
        PLASMAFLOW_TSAN_SUPPRESSIONS;
}
#endif
