/* tests/fuzz_replay.c: the main() that turns a libFuzzer harness (tests/<module>/fuzz_*.c)
 * into a plain test for compilers without libFuzzer (gcc, the ASan+UBSan build).
 *
 *   fuzz_replay_<module>_<unit> [-n MUTANTS] [-l MAX_LEN] FILE_OR_DIR...
 *
 * Feeds every file (and every regular file in every folder) to LLVMFuzzerTestOneInput, then
 * MUTANTS deterministic mutants of each one cut to MAX_LEN bytes (byte flips, insertions,
 * deletions, copies of other slices, truncations; a fixed-seed splitmix64), so the error paths
 * of every reader run under the sanitizers on every CI run. The clang build links the same
 * harness with -fsanitize=fuzzer instead, for coverage-guided runs (tests/CMakeLists.txt). A
 * crash or sanitizer report fails the test; the input that caused it is named first. */
#include <dirent.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static uint64_t rng_state = 0x6b696e65746167ull; /* "kinetag" */

static uint64_t next_random(void)
{
    uint64_t z = (rng_state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

static size_t below(size_t n) { return n ? (size_t)(next_random() % n) : 0; }

/* One mutation of buf[0..*len) in place (capacity cap). */
static void mutate(uint8_t *buf, size_t *len, size_t cap)
{
    static const uint8_t interesting[] = {0, 1, 0x7f, 0x80, 0xff, '\n', '\r', '\t', ' ', '-', '.', 'e', '9', '{', '}',
                                          '[', ']', '"', ',', ':'};
    size_t n = *len;
    switch (below(7)) {
    case 0: /* flip a bit */
        if (n)
            buf[below(n)] ^= (uint8_t)(1u << below(8));
        break;
    case 1: /* an interesting byte */
        if (n)
            buf[below(n)] = interesting[below(sizeof interesting)];
        break;
    case 2: /* insert a byte */
        if (n < cap) {
            size_t at = below(n + 1);
            memmove(buf + at + 1, buf + at, n - at);
            buf[at] = interesting[below(sizeof interesting)];
            *len = n + 1;
        }
        break;
    case 3: /* delete a slice */
        if (n) {
            size_t at = below(n), k = 1 + below(n - at < 16 ? n - at : 16);
            memmove(buf + at, buf + at + k, n - at - k);
            *len = n - k;
        }
        break;
    case 4: /* copy a slice over another */
        if (n > 1) {
            size_t from = below(n), to = below(n), k = 1 + below(32);
            if (from + k > n)
                k = n - from;
            if (to + k > n)
                k = n - to;
            memmove(buf + to, buf + from, k);
        }
        break;
    case 5: /* truncate */
        *len = below(n + 1);
        break;
    default: /* a run of digits, the stuff of absurd counts */
        if (n) {
            size_t at = below(n), k = 1 + below(12);
            for (size_t i = 0; i < k && at + i < n; ++i)
                buf[at + i] = (uint8_t)('0' + below(10));
        }
        break;
    }
}

static int run_file(const char *path, long mutants, size_t max_len)
{
    FILE *f = fopen(path, "rb");
    if (!f) {
        fprintf(stderr, "fuzz_replay: cannot open %s\n", path);
        return 1;
    }
    fseek(f, 0, SEEK_END);
    long size = ftell(f);
    fseek(f, 0, SEEK_SET);
    if (size < 0) {
        fclose(f);
        return 1;
    }
    uint8_t *data = malloc((size_t)size + 1);
    if (!data || fread(data, 1, (size_t)size, f) != (size_t)size) {
        fprintf(stderr, "fuzz_replay: cannot read %s\n", path);
        free(data);
        fclose(f);
        return 1;
    }
    fclose(f);
    fprintf(stderr, "fuzz_replay: %s (%ld bytes, %ld mutants)\n", path, size, mutants);
    LLVMFuzzerTestOneInput(data, (size_t)size);

    size_t base = (size_t)size < max_len ? (size_t)size : max_len;
    size_t cap = base + 64;
    uint8_t *buf = malloc(cap);
    if (!buf) {
        free(data);
        return 1;
    }
    for (long k = 0; k < mutants; ++k) {
        /* Long files are cut at a random point first, so mutants reach past the header. */
        size_t start = (size_t)size > max_len ? below((size_t)size - max_len + 1) * (k % 2) : 0;
        size_t len = base;
        memcpy(buf, data + start, len);
        size_t rounds = 1 + below(4);
        for (size_t r = 0; r < rounds; ++r)
            mutate(buf, &len, cap);
        /* A copy of exactly len bytes, so ASan sees any read past the end. */
        uint8_t *exact = malloc(len ? len : 1);
        if (!exact)
            break;
        memcpy(exact, buf, len);
        LLVMFuzzerTestOneInput(exact, len);
        free(exact);
    }
    free(buf);
    free(data);
    return 0;
}

static int run_path(const char *path, long mutants, size_t max_len)
{
    struct stat st;
    if (stat(path, &st) != 0) {
        fprintf(stderr, "fuzz_replay: %s does not exist\n", path);
        return 1;
    }
    if (!S_ISDIR(st.st_mode))
        return run_file(path, mutants, max_len);
    DIR *d = opendir(path);
    if (!d)
        return 1;
    /* Sorted, so runs are reproducible whatever order the folder lists. */
    char **names = NULL;
    size_t count = 0, capacity = 0;
    struct dirent *e;
    while ((e = readdir(d)) != NULL) {
        if (e->d_name[0] == '.')
            continue;
        if (count == capacity) {
            capacity = capacity ? 2 * capacity : 16;
            char **grown = realloc(names, capacity * sizeof *names);
            if (!grown)
                break;
            names = grown;
        }
        size_t n = strlen(path) + strlen(e->d_name) + 2;
        names[count] = malloc(n);
        if (!names[count])
            break;
        snprintf(names[count], n, "%s/%s", path, e->d_name);
        ++count;
    }
    closedir(d);
    for (size_t i = 1; i < count; ++i)
        for (size_t j = i; j > 0 && strcmp(names[j - 1], names[j]) > 0; --j) {
            char *t = names[j];
            names[j] = names[j - 1];
            names[j - 1] = t;
        }
    int rc = 0;
    for (size_t i = 0; i < count; ++i) {
        struct stat fs;
        if (stat(names[i], &fs) == 0 && S_ISREG(fs.st_mode))
            rc |= run_file(names[i], mutants, max_len);
        free(names[i]);
    }
    free(names);
    return rc;
}

int main(int argc, char **argv)
{
    long mutants = 200;
    size_t max_len = 4096;
    int rc = 0, inputs = 0;
    for (int i = 1; i < argc; ++i) {
        if (!strcmp(argv[i], "-n") && i + 1 < argc) {
            mutants = strtol(argv[++i], NULL, 10);
        } else if (!strcmp(argv[i], "-l") && i + 1 < argc) {
            max_len = (size_t)strtoul(argv[++i], NULL, 10);
        } else {
            rc |= run_path(argv[i], mutants, max_len);
            ++inputs;
        }
    }
    if (!inputs) {
        fprintf(stderr, "usage: %s [-n MUTANTS] [-l MAX_LEN] FILE_OR_DIR...\n", argv[0]);
        return 2;
    }
    fprintf(stderr, "fuzz_replay: done\n");
    return rc;
}
