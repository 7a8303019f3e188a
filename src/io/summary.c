/** @file summary.c
 * The run summary: what a run did and where its time went, printed at the
 * end and written as DIR/summary.json (atomically, last of all) so that a
 * campaign is tabulated from files, not from logs. docs/output.md lists the
 * keys. */
#include "dem2d/summary.h"

#include <math.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

#include "dem2d/params.h"

/* The peak resident memory of this process [bytes]; 0 if unknown. Linux's
 * VmHWM first: getrusage's ru_maxrss keeps the peak of the process image
 * before exec (a Python that started dem2d counts in it). */
static double peak_memory(void)
{
    struct rusage ru;
    char line[256];
    double kb = -1;
    FILE *f = fopen("/proc/self/status", "r");
    while (f && kb < 0 && fgets(line, sizeof line, f))
        if (sscanf(line, "VmHWM: %lf kB", &kb) != 1)
            kb = -1;
    if (f)
        fclose(f);
    if (kb >= 0)
        return 1024.0 * kb;
    if (getrusage(RUSAGE_SELF, &ru) != 0)
        return 0.0;
    return 1024.0 * (double)ru.ru_maxrss; /* kilobytes on Linux, bytes on macOS: a fallback */
}

/* The time not in the timed phases: thermostats, growth, probes, checks. */
static double other_time(const struct sim_timings *t)
{
    double o = t->total - t->forces - t->lists - t->integrate - t->output;
    return o > 0 ? o : 0.0;
}

static void json_string(FILE *f, const char *s)
{
    fputc('"', f);
    for (; s && *s; s++) {
        unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\')
            fprintf(f, "\\%c", c);
        else if (c == '\n')
            fputs("\\n", f);
        else if (c == '\t')
            fputs("\\t", f);
        else if (c < 0x20)
            fprintf(f, "\\u%04x", c);
        else
            fputc(c, f);
    }
    fputc('"', f);
}

/* A number JSON can hold: non-finite ones (a blown-up run's energy) as null. */
static void json_number(FILE *f, double x)
{
    if (isfinite(x))
        fprintf(f, "%.17g", x);
    else
        fputs("null", f);
}

/* The names of the formats in bits, each between quote marks, with sep
 * between them, into out. */
static void format_list(int bits, const char *quote, const char *sep, char *out, size_t size)
{
    const char *name = OUTPUT_FORMAT_NAMES;
    size_t len = 0;
    int k;
    out[0] = '\0';
    for (k = 0; *name && len < size; k++) {
        size_t w = strcspn(name, "|");
        if (bits & (1 << k))
            len += (size_t)snprintf(out + len, size - len, "%s%s%.*s%s", len ? sep : "", quote, (int)w, name, quote);
        name += w + (name[w] == '|');
    }
}

int summary_says_complete(const char *dir)
{
    struct textbuf path = {0};
    char buf[4096];
    size_t n = 0;
    FILE *f;
    textbuf_printf(&path, "%s/summary.json", dir);
    f = path.s ? util_fopen_regular(path.s, "r") : NULL;
    textbuf_free(&path);
    if (!f)
        return 0;
    n = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    buf[n] = '\0';
    return strstr(buf, "\"status\": \"complete\"") != NULL;
}

int summary_write(const struct sim *s, const struct summary_info *in)
{
    const struct sim_timings *t = &s->timing;
    const struct output_run *run = in->run;
    struct output_atomic at;
    char sha[65], host[256] = "", when[32] = "", formats[64];
    time_t now = time(NULL);
    struct tm utc;
    FILE *f;
    util_sha256_hex(run->config_text, strlen(run->config_text), sha);
    gethostname(host, sizeof host - 1);
    if (gmtime_r(&now, &utc))
        strftime(when, sizeof when, "%Y-%m-%dT%H:%M:%SZ", &utc);
    if (!(f = output_atomic_begin(&at, run->dir, "summary.json")))
        return DEM2D_ERUN;
    fprintf(f, "{\n  \"dem2d_version\": ");
    json_string(f, run->version);
    fprintf(f, ",\n  \"status\": ");
    json_string(f, in->status);
    fprintf(f, ",\n  \"finished\": ");
    json_string(f, when);
    fprintf(f, ",\n  \"host\": ");
    json_string(f, host);
    fprintf(f, ",\n  \"config\": \"config.ini\",\n  \"config_sha256\": \"%s\",\n  \"seed\": %lld,\n", sha, run->seed);
    fprintf(f, "  \"kernels\": ");
    json_string(f, run->kernels);
    fprintf(f, ",\n  \"threads\": %d,\n", in->threads);
    fprintf(f, "  \"resumed_from_step\": ");
    if (run->resume_step >= 0)
        fprintf(f, "%lld", run->resume_step);
    else
        fputs("null", f);
    fprintf(f, ",\n  \"first_step\": %lld,\n  \"last_step\": %lld,\n  \"steps\": %lld,\n", t->first_step, s->step,
            t->steps);
    fprintf(f, "  \"particles_first\": %zu,\n  \"particles_last\": %zu,\n  \"time\": ", t->first_particles, s->p.n);
    json_number(f, s->time);
    fprintf(f, ",\n  \"dt\": ");
    json_number(f, s->dt);
    fprintf(f, ",\n  \"total_energy_last_log_row\": ");
    json_number(f, s->now.total);
    fprintf(f, ",\n  \"wall_s\": ");
    json_number(f, t->total);
    fprintf(f, ",\n  \"loop_s\": ");
    json_number(f, t->loop);
    fprintf(f, ",\n  \"steps_per_s\": ");
    json_number(f, t->loop > 0 ? (double)t->steps / t->loop : 0.0);
    fprintf(f, ",\n  \"particle_steps_per_s\": ");
    json_number(f, t->loop > 0 ? t->particle_steps / t->loop : 0.0);
    fprintf(f, ",\n  \"phases_s\": {\"forces\": ");
    json_number(f, t->forces);
    fprintf(f, ", \"neighbour_lists\": ");
    json_number(f, t->lists);
    fprintf(f, ", \"integration\": ");
    json_number(f, t->integrate);
    fprintf(f, ", \"output\": ");
    json_number(f, t->output);
    fprintf(f, ", \"other\": ");
    json_number(f, other_time(t));
    fprintf(f, "},\n  \"neighbour_list_builds\": %lld,\n  \"peak_memory_bytes\": %.0f,\n", t->builds, peak_memory());
    fprintf(f, "  \"growth_booking\": {\"by_lists\": %lld, \"by_grid\": %lld},\n", (long long)s->growth.book.by_lists,
            (long long)s->growth.book.by_grid);
    format_list(run->formats, "\"", ", ", formats, sizeof formats);
    fprintf(f, "  \"files\": {\"snapshots\": %lld, \"snapshot_formats\": [%s], \"log_rows\": %lld, "
               "\"checkpoints\": %lld}\n}\n", t->snapshots, formats, t->log_rows, t->checkpoints);
    return output_atomic_commit(&at);
}

void summary_print(const struct sim *s, const struct summary_info *in, FILE *f)
{
    const struct sim_timings *t = &s->timing;
    double total = t->total > 0 ? t->total : 1.0;
    char formats[64];
    format_list(in->run->formats, "", ", ", formats, sizeof formats);
    fprintf(f,
            "dem2d: where the time went: forces %.3g s (%.1f %%), neighbour lists %.3g s (%.1f %%, %lld builds), "
            "integration %.3g s (%.1f %%), output %.3g s (%.1f %%), other %.3g s (%.1f %%); peak memory %.1f MB\n",
            t->forces, 100 * t->forces / total, t->lists, 100 * t->lists / total, t->builds, t->integrate,
            100 * t->integrate / total, t->output, 100 * t->output / total, other_time(t),
            100 * other_time(t) / total, peak_memory() / 1e6);
    fprintf(f, "dem2d: wrote %lld snapshot%s (%s), %lld log row%s and %lld checkpoint%s into %s; summary.json\n",
            t->snapshots, t->snapshots == 1 ? "" : "s", formats, t->log_rows, t->log_rows == 1 ? "" : "s",
            t->checkpoints, t->checkpoints == 1 ? "" : "s", in->run->dir);
    fprintf(f,
            "dem2d: %lld steps of %zu particles in %.3f s (%.4g particle-steps/s); "
            "the final log row, snapshot and checkpoint took %.3f s\n",
            t->steps, s->p.n, t->loop, t->loop > 0 ? t->particle_steps / t->loop : 0.0, t->end_writes);
}
