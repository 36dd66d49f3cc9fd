// LeakSanitizer suppressions built into the test binary (the hook is only read by sanitizer builds;
// elsewhere it is an unused function). Mesa's OSMesa keeps a small framebuffer record for every
// context made current and never frees it (osmesa.c: osmesa_destroy_buffer is "unused for now"):
// about 200 bytes per context, in libOSMesa, not ours to fix. Nothing of plasmaflow is suppressed.
extern "C" const char* __lsan_default_suppressions() { return "leak:libOSMesa.so\n"; }
