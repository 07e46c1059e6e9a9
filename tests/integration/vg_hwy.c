/* vg_hwy.c: preloaded only by test_valgrind.py. Highway's static
 * initializer measures its benchmark timer with rdtscp, which valgrind
 * 3.19 does not emulate on a CPU whose cpuid omits it; this answers
 * hwy::platform::TimerResolution() (through libhwy's PLT) without it. */
unsigned long long rt_vg_hwy_timer_resolution(void)
	__asm__("_ZN3hwy8platform15TimerResolutionEv");

unsigned long long rt_vg_hwy_timer_resolution(void)
{
	return 1;
}
