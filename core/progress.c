#include "core/progress.h"

#include "core/clock.h"
#include "core/log.h"

#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

static double kt__progress_monotonic(void *user)
{
    (void)user;
    return kt_clock_seconds();
}

static double kt__progress_now(const kt_progress *p) { return p->opt.clock(p->opt.clock_user); }

void kt_progress_begin(kt_progress *p, const char *label, size_t total)
{
    kt_progress_begin_opts(p, label, total, NULL);
}

void kt_progress_begin_opts(kt_progress *p, const char *label, size_t total,
                            const kt_progress_options *opt)
{
    if (!p)
        return;
    memset(p, 0, sizeof *p);
    if (opt)
        p->opt = *opt;
    if (!p->opt.stream)
        p->opt.stream = kt_log_get_stream();
    if (!p->opt.clock)
        p->opt.clock = kt__progress_monotonic;
    if (!(p->opt.line_interval > 0.0))
        p->opt.line_interval = 5.0;
    if (!(p->opt.redraw_interval > 0.0))
        p->opt.redraw_interval = 0.1;
    if (p->opt.bar_width <= 0)
        p->opt.bar_width = 24;
    if (p->opt.bar_width > 100)
        p->opt.bar_width = 100;

    snprintf(p->label, sizeof p->label, "%s", label ? label : "");
    p->total = total;
    p->active = 1;
    p->silent = !kt_log_enabled(KT_LOG_INFO);

    int tty;
    if (p->opt.tty == KT_PROGRESS_TTY_YES)
        tty = 1;
    else if (p->opt.tty == KT_PROGRESS_TTY_NO)
        tty = 0;
    else
        tty = isatty(fileno(p->opt.stream));
    /* CI consoles often claim to be terminals but show each \r redraw as a new line. */
    const char *ci = getenv("CI");
    if (ci && ci[0])
        tty = 0;
    p->tty_mode = tty;

    p->t_start = kt__progress_now(p);
    p->t_next = p->t_start + (tty ? p->opt.redraw_interval : p->opt.line_interval);
}

/* "1:05", "12:00:03"; "?" for times that do not fit (rate near zero). */
static void kt__progress_fmt_time(char *buf, size_t cap, double seconds)
{
    if (!(seconds >= 0.0) || seconds > 359999.0) {
        snprintf(buf, cap, "?");
        return;
    }
    long s = (long)(seconds + 0.5);
    if (s >= 3600)
        snprintf(buf, cap, "%ld:%02ld:%02ld", s / 3600, (s / 60) % 60, s % 60);
    else
        snprintf(buf, cap, "%ld:%02ld", s / 60, s % 60);
}

static void kt__progress_fmt_rate(char *buf, size_t cap, double rate)
{
    if (rate >= 100.0)
        snprintf(buf, cap, "%.0f/s", rate);
    else
        snprintf(buf, cap, "%.1f/s", rate);
}

/* Seconds left at the mean rate so far; negative when unknown. */
static double kt__progress_remaining(const kt_progress *p, double rate)
{
    if (!(rate > 0.0))
        return -1.0;
    size_t left = p->done < p->total ? p->total - p->done : 0;
    return (double)left / rate;
}

static void kt__progress_draw(kt_progress *p, double now, int final)
{
    double elapsed = now - p->t_start;
    double rate = elapsed > 0.0 ? (double)p->done / elapsed : 0.0;
    char rate_s[32], eta_s[32], line[256];
    kt__progress_fmt_rate(rate_s, sizeof rate_s, rate);
    int n;

    if (p->tty_mode) {
        if (p->total > 0) {
            double frac = (double)p->done / (double)p->total;
            if (frac > 1.0)
                frac = 1.0;
            char bar[104];
            int w = p->opt.bar_width, fill = (int)(frac * w);
            for (int i = 0; i < w; ++i)
                bar[i] = i < fill ? '#' : '.';
            bar[w] = '\0';
            kt__progress_fmt_time(eta_s, sizeof eta_s, final ? elapsed : kt__progress_remaining(p, rate));
            n = snprintf(line, sizeof line, "\r%s [%s] %zu/%zu %5.1f%% %s %s %s", p->label, bar, p->done,
                         p->total, 100.0 * frac, rate_s, final ? "in" : "ETA", eta_s);
        } else {
            n = snprintf(line, sizeof line, "\r%s %zu %s", p->label, p->done, rate_s);
        }
    } else {
        kt__progress_fmt_time(eta_s, sizeof eta_s, elapsed);
        if (final)
            n = p->total > 0 ? snprintf(line, sizeof line, "%s: done %zu/%zu in %s (%s)\n", p->label, p->done,
                                        p->total, eta_s, rate_s)
                             : snprintf(line, sizeof line, "%s: done %zu in %s (%s)\n", p->label, p->done,
                                        eta_s, rate_s);
        else if (p->total > 0) {
            double frac = (double)p->done / (double)p->total;
            char left[32];
            kt__progress_fmt_time(left, sizeof left, kt__progress_remaining(p, rate));
            n = snprintf(line, sizeof line, "%s: %zu/%zu (%.1f%%), %s, ETA %s\n", p->label, p->done, p->total,
                         100.0 * (frac > 1.0 ? 1.0 : frac), rate_s, left);
        } else {
            n = snprintf(line, sizeof line, "%s: %zu, %s, %s elapsed\n", p->label, p->done, rate_s, eta_s);
        }
    }
    if (n < 0)
        return;
    size_t len = (size_t)n < sizeof line ? (size_t)n : sizeof line - 1;
    if (p->tty_mode) {
        /* Blank what a longer previous line left behind, then finish the line if final. */
        int pad = p->last_len - (int)len;
        while (pad-- > 0 && len < sizeof line - 2)
            line[len++] = ' ';
        p->last_len = (int)len;
        if (final)
            line[len++] = '\n';
    }
    kt_log_write_raw(p->opt.stream, line, len, p->tty_mode && !final);
}

void kt_progress_update(kt_progress *p, size_t done)
{
    if (!p || !p->active)
        return;
    p->done = done;
    if (p->silent)
        return;
    double now = kt__progress_now(p);
    if (now < p->t_next)
        return;
    kt__progress_draw(p, now, 0);
    p->t_next = now + (p->tty_mode ? p->opt.redraw_interval : p->opt.line_interval);
}

void kt_progress_add(kt_progress *p, size_t n)
{
    if (p)
        kt_progress_update(p, p->done + n);
}

void kt_progress_end(kt_progress *p)
{
    if (!p || !p->active)
        return;
    p->active = 0;
    if (p->silent)
        return;
    kt__progress_draw(p, kt__progress_now(p), 1);
}
