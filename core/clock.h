/* core/clock.h: the monotonic clock the stages time themselves with (progress bars, stage
 * and solve times in reports). Never the wall clock: a time-of-day change must not make a
 * duration negative. */
#ifndef KT_CORE_CLOCK_H
#define KT_CORE_CLOCK_H

/* Seconds on CLOCK_MONOTONIC from an arbitrary origin; only differences mean anything. */
double kt_clock_seconds(void);

#endif
