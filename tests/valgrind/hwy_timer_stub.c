/* tests/valgrind/hwy_timer_stub.c: lets valgrind run the kinetag binary (LD_PRELOAD for the
 * "valgrind" label's runs of kinetag only; never linked into kinetag).
 *
 * kinetag links OpenCV's videoio, whose libavcodec loads libjxl and with it Highway
 * (libhwy.so.1). Highway's load-time initialiser calls hwy::platform::TimerResolution(),
 * which times RDTSCP; valgrind 3.19 decodes RDTSCP only when the host's CPUID reports it, and
 * this machine's virtual CPU does not, so every process died with SIGILL before main. The
 * initialiser reaches the function through the PLT, so a definition loaded first takes its
 * place. Highway's timers are only used by its own benchmarks, never by the JPEG XL decoder
 * nor by kinetag, so the answer (1 tick) changes nothing that runs. */
#include <stdint.h>

uint64_t kt_valgrind_hwy_timer_resolution(void) __asm__("_ZN3hwy8platform15TimerResolutionEv");

uint64_t kt_valgrind_hwy_timer_resolution(void)
{
    return 1;
}
