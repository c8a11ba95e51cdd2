/* tests/kt_gltf_validator.h: runs the Khronos glTF-Validator (npm gltf-validator, installed
 * into tests/gltf_validator by scripts/setup.sh) with node on a written file. Every test that
 * writes glTF includes this; KT_NODE and KT_GLTF_VALIDATOR_DIR come from tests/CMakeLists.txt.
 * A missing validator fails the test, it never skips it. */
#ifndef KT_TESTS_GLTF_VALIDATOR_H
#define KT_TESTS_GLTF_VALIDATOR_H

#include <stdio.h>
#include <sys/wait.h>
#include <unistd.h>

/* Runs the validator on `path` and prints its report; returns its exit status (0: no errors,
 * no warnings), or -1 when the validator is not installed (with a message saying how to
 * install it) or cannot be started. */
static inline int kt_test_gltf_validate(const char *path)
{
    char check[1024];
    snprintf(check, sizeof check, "%s/node_modules/gltf-validator/package.json", KT_GLTF_VALIDATOR_DIR);
    if (access(check, R_OK) != 0 || access(KT_NODE, X_OK) != 0) {
        fprintf(stderr,
                "glTF-Validator missing: need node (%s) and %s; run scripts/setup.sh "
                "(it runs npm ci in tests/gltf_validator)\n",
                KT_NODE, check);
        return -1;
    }
    char cmd[2048];
    snprintf(cmd, sizeof cmd, "'%s' '%s/validate.mjs' '%s' 2>&1", KT_NODE, KT_GLTF_VALIDATOR_DIR, path);
    FILE *p = popen(cmd, "r");
    if (!p)
        return -1;
    char line[1024];
    while (fgets(line, sizeof line, p))
        fputs(line, stdout); /* the summary, and every warning or error */
    int rc = pclose(p);
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

#endif
